//! The health report of a match, without ground truth: the kernel's [`MapHealth`] of the
//! vertex map on the cleaned, unit-area meshes, the pair's unsupervised loss terms, and a
//! plain warning for each figure outside the bounds a good map keeps.
//!
//! The bounds (`duofm_kernel::correspondence::health::{MIRRORED_MAX, COVERAGE_MIN,
//! JUMPS_MAX}`) were set on TOSCA_r pairs
//! scored afterwards against their ground truth; how well they separate good maps from
//! flipped ones is in BENCHMARKS.md ("Health report").

use duofm_kernel::correspondence::{map_health, MapHealth};
use duofm_kernel::fmap::PairOutput;
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::matching::Repair;

/// The health report of one map.
#[derive(Clone, Debug)]
pub struct Report {
    /// The map's figures.
    pub health: MapHealth,
    /// `‖CCᵀ − I‖²` of the pair's functional map.
    pub loss_c: f64,
    /// `‖CΛ̂₁ − Λ̂₂C‖²` of the pair's functional map.
    pub loss_lap: f64,
    /// One sentence per figure out of bounds (empty for a map that looks healthy).
    pub warnings: Vec<String>,
    /// What the orientation repair did (`None`: it did not run).
    pub repair: Option<Repair>,
}

impl Report {
    /// The report of the map `t12` (cleaned source vertex → cleaned target vertex) between
    /// the precomputed shapes `a` and `b`, with `fmap` the map layer's output.
    pub fn new(
        a: &ShapeData,
        b: &ShapeData,
        t12: &[usize],
        fmap: &PairOutput,
    ) -> Result<Self, String> {
        let health = map_health(&a.vertices, &a.faces, &b.vertices, &b.faces, t12)
            .map_err(|e| format!("health report: {e}"))?;
        let pct = |x: f64| (100.0 * x).round();
        let mut warnings = Vec::new();
        if health.looks_mirrored() {
            warnings.push(format!(
                "this map looks mirrored on {} % of the surface (left and right swapped there)",
                pct(health.mirrored)
            ));
        }
        if health.looks_collapsed(a.vertices.len(), b.vertices.len()) {
            warnings.push(format!(
                "this map reaches only {} % of the target's surface (parts collapsed onto others)",
                pct(health.coverage)
            ));
        }
        if health.looks_torn() {
            warnings.push(format!(
                "this map tears the surface: {:.1} % of the source's edges jump across the target \
                 (typically a part matched to the wrong place or side)",
                100.0 * health.jumps
            ));
        }
        Ok(Report {
            health,
            loss_c: fmap.loss_c,
            loss_lap: fmap.loss_lap,
            warnings,
            repair: None,
        })
    }

    /// The report with what the orientation repair did to the map.
    pub fn with_repair(mut self, repair: Option<Repair>) -> Self {
        self.repair = repair;
        self
    }

    /// Whether every figure is within bounds.
    pub fn ok(&self) -> bool {
        self.warnings.is_empty()
    }

    /// One line of figures, for stderr.
    pub fn summary(&self) -> String {
        let h = &self.health;
        format!(
            "orientation kept {:.1} %, mirrored {:.1} %, collapsed {:.1} %, coverage {:.1} %, \
             stretch {:.2}, jumps {:.2} %, ‖CCᵀ−I‖² {:.3}",
            100.0 * h.orientation_kept,
            100.0 * h.mirrored,
            100.0 * h.collapsed,
            100.0 * h.coverage,
            h.stretch_median,
            100.0 * h.jumps,
            self.loss_c
        ) + &match self.repair {
            Some(r) if !r.applied => {
                "; repair tried, the network's map kept, refined by ZoomOut (no repaired map scored better)"
                    .to_string()
            }
            Some(r) if r.from_anchors => format!(
                "; repaired: mirrored {:.1} % → {:.1} % (remapped from the anchors the map keeps consistent{}: it distorts geodesic distances less)",
                100.0 * r.mirrored_before,
                100.0 * r.mirrored_after,
                if r.from_reverse {
                    ", after matching the other way"
                } else {
                    ""
                }
            ),
            Some(r) if r.from_reverse => format!(
                "; repaired: mirrored {:.1} % → {:.1} % (matched the other way, target → source, and turned around: it distorts geodesic distances less)",
                100.0 * r.mirrored_before,
                100.0 * r.mirrored_after
            ),
            Some(r) => format!(
                "; repaired: mirrored {:.1} % → {:.1} % ({}{} round{} through the target's symmetry, ZoomOut)",
                100.0 * r.mirrored_before,
                100.0 * r.mirrored_after,
                if r.from_descriptors {
                    "the map from descriptors alone, "
                } else {
                    ""
                },
                r.rounds,
                if r.rounds == 1 { "" } else { "s" }
            ),
            None => String::new(),
        }
    }

    /// The report as a JSON object (field names are a contract: kept stable).
    pub fn to_json(&self) -> String {
        let h = &self.health;
        let num = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                "null".to_string()
            }
        };
        let warnings: Vec<String> = self.warnings.iter().map(|w| json_string(w)).collect();
        format!(
            "{{\"ok\":{},\"orientation_kept\":{},\"mirrored\":{},\"collapsed\":{},\
             \"coverage\":{},\"stretch_median\":{},\"jumps\":{},\"loss_c\":{},\
             \"loss_lap\":{},\"warnings\":[{}],\"repair\":{}}}",
            self.ok(),
            num(h.orientation_kept),
            num(h.mirrored),
            num(h.collapsed),
            num(h.coverage),
            num(h.stretch_median),
            num(h.jumps),
            num(self.loss_c),
            num(self.loss_lap),
            warnings.join(","),
            match self.repair {
                Some(r) => format!(
                    "{{\"applied\":{},\"mirrored_before\":{},\"mirrored_after\":{},\"rounds\":{},\"flipped\":{},\"from_descriptors\":{},\"from_reverse\":{},\"from_anchors\":{}}}",
                    r.applied,
                    num(r.mirrored_before),
                    num(r.mirrored_after),
                    r.rounds,
                    r.flipped,
                    r.from_descriptors,
                    r.from_reverse,
                    r.from_anchors
                ),
                None => "null".to_string(),
            }
        )
    }
}

/// `s` as a JSON string literal (quotes, backslashes and control characters escaped).
pub fn json_string(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}
