//! Matching a pair with a trained network: the glue every host shares (the CLI, the page,
//! the C library, the Python package and the microcontroller example).
//!
//! For each shape: the WKS descriptors of its spectrum (`descriptors::wks`) go through the
//! DiffusionNet (`nn`), giving features `F` (`n × d`). For the pair, the regularised
//! functional-map layer (`fmap::pair_loss`, DUO-FM eq. 1 with the resolvent mask) solves
//! `C₂₁` from the spectral coefficients of `F₁`, `F₂`, and the vertex map `T₁₂` is the
//! nearest neighbour of each row of `Φ₁ C₂₁ᵀ` among the rows of `Φ₂`
//! (`correspondence::map_from_fmap`), optionally refined by ZoomOut (Melzi et al. 2019).
//! Matching reads only the Laplacian basis: the complex one is not needed (`kq = 0`).
//!
//! **Orientation repair** (on by default, [`Refinement`]): when the network's map's own
//! health report (`correspondence::map_health`, before any ZoomOut) says it looks mirrored,
//! collapsed or torn — which on shapes
//! unlike the training set mostly means that part of the surface went to the mirror side —
//! the map is refined by ZoomOut, then up to [`REPAIR_ROUNDS`] times the part whose images
//! are reversed is sent back through the target's intrinsic symmetry
//! (`correspondence::self_symmetry`, `correspondence::orientation_repair`) and refined
//! again; a round is kept only when it lowers the mirrored share, and the repaired map
//! replaces the network's only when its [`repair_score`] (which also counts torn edges) is
//! better than that of the network's map refined by the same ZoomOut. The map from
//! descriptors alone (`correspondence::descriptor_map`: WKS and its orientation fields, no
//! network), repaired the same way, is the second candidate: it is returned instead when it
//! scores better than the network's candidate and tears no more edges than the network's
//! map did, as it came or as that candidate, which is the case where the network, off its
//! training set, tore the map apart. All candidates are compared as refined by the same
//! ZoomOut ([`REPAIR_ZOOMOUT`]), so a flagged map that ZoomOut alone makes healthy is handed
//! over as a healthy one is. The map handed over gets a last ZoomOut on the whole spectrum
//! ([`ZOOMOUT`]). When that map still looks broken, the pair is matched the other way
//! (target → source, the same steps) and turned around (`correspondence::invert_map`); that
//! map is handed over instead when its geodesic distortion
//! (`correspondence::geodesic_distortion`: the mean change of geodesic distances, blind to
//! a mirror image but not to a part sent to the wrong place) is below [`REVERSE_MARGIN`]
//! times the first one's. The map chosen, when it still looks broken, is remapped from the
//! anchors it keeps consistent (`correspondence::anchor_remap`: the geodesic distances to
//! the farthest-point anchors whose mutual distances it keeps) and refined by ZoomOut; that
//! map is handed over when it keeps at least [`ANCHOR_KEEP`] of the source's area where the
//! map had it, tears no more of its edges and distorts geodesic distances below
//! [`REVERSE_MARGIN`] times as much. A map that looks healthy is refined by the same ZoomOut
//! (the default; off, it is returned as the network gives it). A pair above
//! [`REFINE_MAX_VERTICES`] gets the network's map: neither the repair nor ZoomOut runs.
//!
//! The repair's independent parts run side by side on two threads with the `parallel`
//! feature (and one after the other without it, the same maps either way): the symmetry
//! beside the descriptor map, the three smoothings of each beside one another, and the
//! network's rounds beside the descriptor map's (BENCHMARKS.md, "Time").

use crate::correspondence::symmetry::JUMPS_WEIGHT;
use crate::correspondence::{
    anchor_remap, descriptor_map, geodesic_distortion, invert_map, low_pass, map_from_fmap,
    map_health, repair_with_symmetry, self_symmetry, vertex_orientation, zoomout, AnchorParams,
    Described, EdgeGraph, MapHealth, SymmetryParams,
};
use crate::descriptors::shape_wks;
use crate::fmap::{pair_loss, FmapParams, PairOutput, PairShape};
use crate::io::shape_npz::ShapeData;
use crate::nn::{DiffusionNet, Mode, ShapeInput, Tape};
use crate::{Error, Result};
use alloc::vec;
use alloc::vec::Vec;

/// ZoomOut settings of the map handed over `(k_init, k_final, step)`, healthy or repaired:
/// from the map layer's size to the whole precomputed spectrum (128 eigenvectors, capped by
/// both spectra). Against `(30, 100, 3)` (pyFM's defaults and the DUO-FM reference's
/// commented-out variant) it took 142 healthy TOSCA_r maps from 2.33 to 2.21 (85 better by
/// more than 0.1, 6 worse) and 48 repaired ones from 4.73 to 4.53.
pub const ZOOMOUT: (usize, usize, usize) = (30, 128, 4);

/// Rounds of the orientation repair at most (each: flip the mirrored part, then ZoomOut).
pub const REPAIR_ROUNDS: usize = 2;

/// ZoomOut settings inside the repair `(k_init, k_final, step)`, between its rounds: 30 → 100
/// in coarse steps (few nearest-neighbour searches). The map the repair hands over gets
/// [`ZOOMOUT`] last (on 48 repaired TOSCA_r pairs: 5.01 without it, 4.53 with it).
pub const REPAIR_ZOOMOUT: (usize, usize, usize) = (30, 100, 10);

/// The repair and ZoomOut run only when both working meshes have at most this many
/// vertices: ZoomOut searches all target vertices for every source vertex (quadratic), which
/// takes about a second at 5 000 vertices and half a minute at 28 000 (TOSCA's cat pair, two
/// cores: `cargo bench --bench zoomout`), against 1.5 s for that pair's whole match without
/// it. Larger pairs get the network's map, whatever the [`Refinement`].
pub const REFINE_MAX_VERTICES: usize = 10_000;

/// A map the repair leaves looking broken is replaced by the pair matched the other way and
/// turned around only when that one's geodesic distortion is below this share of its own:
/// a clear margin, so that two maps about as good do not trade places on noise.
pub const REVERSE_MARGIN: f64 = 0.98;

/// The anchor remap (`correspondence::anchor_remap`) of a map the repair leaves looking
/// broken is handed over only when it keeps at least this share of the source's area within
/// [`ANCHOR_RADIUS`] of where that map sent it (and tears no more of its edges): it is meant
/// to set a misplaced part right, and a remap that moves much of the surface trusted too
/// little of the map. A person turned front to back (and so left to right, orientation kept)
/// is nearly an isometry, which neither the health report nor the geodesic distortion sees:
/// on TOSCA_r such remaps kept 0.46–0.51 of the area. Of the 17 other remaps (of the 44
/// maps the repair left broken) that distorted less, the four that made cat maps worse
/// (4.8 → 8.4, 3.9 → 10.9, 5.8 → 8.4, 10.5 → 12.8) kept 0.57–0.71, and 9 of the 10 that
/// set a part right 0.81–0.97: the bound gives up the tenth (michael19 → 5 kept 0.60:
/// 23.6 → 4.6) rather than make maps worse. The tear test drops three that were worse by
/// 0.7–1.0 (and one better, cat1 → 5: 7.3 → 5.0).
pub const ANCHOR_KEEP: f64 = 0.75;

/// The distance (on the unit-area target, straight-line) within which a vertex's image
/// counts as kept by [`ANCHOR_KEEP`].
pub const ANCHOR_RADIUS: f64 = 0.05;

/// Farthest-point sources of the geodesic distortion that compares the two directions
/// (`2 ×` this many Dijkstra runs per map).
pub const DISTORTION_SOURCES: usize = 32;

/// Eigenfunctions the per-vertex orientation is smoothed on before the mirrored part is
/// chosen (`correspondence::orientation_repair`).
pub const REPAIR_SMOOTH: usize = 20;

/// How a match is refined after the network's map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Refinement {
    /// ZoomOut ([`ZOOMOUT`]) on the network's map when it looks healthy, up to
    /// [`REFINE_MAX_VERTICES`] (a flagged map gets the repair's own refinement, whether the
    /// repair is kept or not).
    pub zoomout: bool,
    /// The orientation repair of maps whose health report looks broken (module docs).
    pub repair: bool,
}

impl Default for Refinement {
    /// The default match: ZoomOut on healthy maps, repair of broken ones.
    fn default() -> Self {
        Refinement {
            zoomout: true,
            repair: true,
        }
    }
}

/// What the orientation repair did to one map.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Repair {
    /// Mirrored share of the network's map (before ZoomOut).
    pub mirrored_before: f64,
    /// Mirrored share of the map returned.
    pub mirrored_after: f64,
    /// Rounds kept (0: ZoomOut alone was best); with [`Repair::from_reverse`], those of
    /// the repair the other way.
    pub rounds: usize,
    /// Vertices sent through the symmetry in the kept rounds (with
    /// [`Repair::from_reverse`], the other way's: target vertices).
    pub flipped: usize,
    /// Whether the map returned is a repaired one: a repair that does not end with a
    /// better [`repair_score`] than the network's map refined by the same ZoomOut is
    /// dropped, and the network's map returned refined by [`ZOOMOUT`] (whatever
    /// [`Refinement::zoomout`] says: a flagged map is never handed over raw).
    pub applied: bool,
    /// Whether the map returned is the descriptor map (`correspondence::descriptor_map`,
    /// repaired the same way) rather than the network's: it is when its [`repair_score`] is
    /// lower than the network's candidate's (repaired or not, refined by the same ZoomOut)
    /// and it tears no more of the source's edges (`jumps`) than the network's map, as it
    /// came or as that candidate. With [`Repair::from_reverse`]: whether the map matched
    /// the other way was.
    pub from_descriptors: bool,
    /// Whether the map returned is the pair matched the other way (target → source, the
    /// same steps) and turned around: it is when the repair left this direction's map looking
    /// broken and the other one distorts geodesic distances clearly less
    /// ([`REVERSE_MARGIN`]).
    pub from_reverse: bool,
    /// Whether the map returned is the remap from the anchors that the map the steps above
    /// chose keeps consistent (`correspondence::anchor_remap`, refined by ZoomOut): it is
    /// when that map still looked broken and the remap keeps most of it ([`ANCHOR_KEEP`]),
    /// tears no more and distorts geodesic distances clearly less ([`REVERSE_MARGIN`]).
    /// `mirrored_after` is the remap's; the other figures describe the map it came from.
    pub from_anchors: bool,
}

/// The figure the repair compares candidate maps by (smaller is better): the mirrored share
/// plus 10 times the torn-edge share (`correspondence::symmetry::JUMPS_WEIGHT`), the same
/// trade-off the symmetry and descriptor maps are chosen by.
pub fn repair_score(h: &MapHealth) -> f64 {
    h.mirrored + JUMPS_WEIGHT * h.jumps
}

/// The map layer's settings for matching: the defaults without the complex basis.
pub fn match_params() -> FmapParams {
    FmapParams {
        kq: 0,
        ..FmapParams::default()
    }
}

/// A shape ready for matching: its precomputation, features and map-layer data.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The precomputation (cleaned, unit-area mesh).
    pub data: ShapeData,
    /// Network output, `n × c_out`.
    pub features: Vec<f64>,
    /// Map-layer data (no complex basis).
    pub pair: PairShape,
}

/// Runs the network on a precomputed shape (`threads`: for its products; 1 without the
/// `parallel` feature).
///
/// Fails with [`Error::InvalidParameter`] when the shape has fewer eigenpairs than the
/// functional map's size or WKS has another width than the network's input.
pub fn prepare(net: &DiffusionNet<f32>, data: ShapeData, threads: usize) -> Result<Prepared> {
    prepare_with(net, data, &mut Tape::with_threads(threads))
}

/// [`prepare`] with a caller's tape (its threads; its buffers grow to the largest shape and
/// are reused, so shapes prepared one after the other fault in no new memory).
pub fn prepare_with(
    net: &DiffusionNet<f32>,
    data: ShapeData,
    tape: &mut Tape<f32>,
) -> Result<Prepared> {
    if data.evals.len() < match_params().k {
        return Err(Error::InvalidParameter {
            what: "matching needs at least as many eigenpairs as the functional map's size",
        });
    }
    let features = network_features(net, &data, tape)?;
    let pair = PairShape::new(
        &data.evecs,
        &data.evals,
        &data.mass,
        Vec::new(),
        &[],
        &match_params(),
    )?;
    Ok(Prepared {
        features,
        pair,
        data,
    })
}

/// The network's output on a precomputed shape (`n × c_out`, in f64): WKS in, features out,
/// in inference mode on the caller's tape.
pub fn network_features(
    net: &DiffusionNet<f32>,
    data: &ShapeData,
    tape: &mut Tape<f32>,
) -> Result<Vec<f64>> {
    let n = data.n();
    let input = ShapeInput::<f32>::from_f64(
        &data.evecs,
        &data.evals,
        &data.mass,
        &data.grad_x,
        &data.grad_y,
    )?;
    let w: Vec<f32> = shape_wks(data)?.iter().map(|&v| v as f32).collect();
    if net.config.c_in * n != w.len() {
        return Err(Error::InvalidParameter {
            what: "the model's input channels differ from the WKS width",
        });
    }
    let mut out = vec![0.0f32; n * net.config.c_out];
    net.forward(&input, &w, Mode::Infer, tape, &mut out)?;
    Ok(out.iter().map(|&v| v as f64).collect())
}

/// The vertex map `T₁₂` (one target vertex per source vertex, both as prepared) and the
/// map layer's output it came from (`C` and the pair's loss terms); `d` is the feature
/// width, `refine` adds ZoomOut ([`ZOOMOUT`]). Broken maps are repaired (the default
/// [`Refinement`]; [`vertex_map_refined`] chooses).
pub fn vertex_map_and_fmap(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    refine: bool,
) -> Result<(Vec<usize>, PairOutput)> {
    let r = Refinement {
        zoomout: refine,
        ..Refinement::default()
    };
    vertex_map_refined(a, b, d, r).map(|(t, o, _)| (t, o))
}

/// [`vertex_map_and_fmap`] with its refinement chosen, and what the repair did (`None`
/// when it did not run: repair off, or a map that looks healthy).
///
/// Above [`REFINE_MAX_VERTICES`] the network's map is handed over as it is. Below, the
/// health report that decides on the repair is always the network's map's, before any
/// ZoomOut: a map that looks healthy is handed over (refined when `r.zoomout`), one that looks
/// broken goes through the repair whether or not ZoomOut was asked for (the repair refines
/// its candidates itself), and when the repair is dropped the network's map is handed over
/// refined by [`ZOOMOUT`], as it was compared. A map the repair leaves looking broken is
/// compared with the pair matched the other way (target → source, the same steps, refined
/// by ZoomOut even without `r.zoomout`) and
/// turned around (`correspondence::invert_map`): that one is handed over instead when its
/// geodesic distortion (`correspondence::geodesic_distortion`, [`DISTORTION_SOURCES`]
/// sources) is below [`REVERSE_MARGIN`] times this one's. The map chosen, when it still
/// looks broken, is compared in turn with its remap from the anchors it keeps consistent
/// (`correspondence::anchor_remap`, refined by [`ZOOMOUT`]): the remap is handed over when it
/// keeps [`ANCHOR_KEEP`] of the source's area within [`ANCHOR_RADIUS`] of the map's images,
/// tears no more of the source's edges (`jumps`) and its distortion is below
/// [`REVERSE_MARGIN`] times the map's.
pub fn vertex_map_refined(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    r: Refinement,
) -> Result<(Vec<usize>, PairOutput, Option<Repair>)> {
    let (t, o, rep) = one_way(a, b, d, r)?;
    let Some(rep) = rep else {
        return Ok((t, o, None));
    };
    if !health(a, b, &t)?.looks_broken(a.data.n(), b.data.n()) {
        return Ok((t, o, Some(rep)));
    }
    // The other way is refined by ZoomOut whatever `r.zoomout` says, as a flagged map is:
    // a raw map would be compared with (and could replace) a refined one.
    let refined = Refinement { zoomout: true, ..r };
    let (back, _, back_rep) = one_way(b, a, d, refined)?;
    let turned = invert_map(&a.data.vertices, &back)?;
    let ga = EdgeGraph::new(&a.data.vertices, &a.data.faces)?;
    let gb = EdgeGraph::new(&b.data.vertices, &b.data.faces)?;
    let here = geodesic_distortion(&ga, &a.data.mass, &gb, &t, DISTORTION_SOURCES)?;
    let there = geodesic_distortion(&ga, &a.data.mass, &gb, &turned, DISTORTION_SOURCES)?;
    let (t, rep, here) = if there < REVERSE_MARGIN * here {
        // The figures say how the map handed over was made: the other way's repair (none
        // when that direction's map looked healthy), from this direction's network map.
        let back_rep = back_rep.unwrap_or(Repair {
            rounds: 0,
            flipped: 0,
            from_descriptors: false,
            ..rep
        });
        let rep = Repair {
            mirrored_after: health(a, b, &turned)?.mirrored,
            applied: true,
            from_reverse: true,
            rounds: back_rep.rounds,
            flipped: back_rep.flipped,
            from_descriptors: back_rep.from_descriptors,
            ..rep
        };
        (turned, rep, there)
    } else {
        (t, rep, here)
    };
    // The map chosen, remapped from the anchors it keeps consistent: it sets a misplaced
    // part right from the rest, and is handed over when it keeps most of the map where it
    // was, tears no more of the source's edges and distorts geodesic distances clearly less.
    let mut remap = anchor_remap(&ga, &gb, &t, &AnchorParams::default())?;
    refine_zoomout(a, b, &mut remap, ZOOMOUT)?;
    if kept_share(&a.data.mass, &b.data.vertices, &t, &remap) < ANCHOR_KEEP {
        return Ok((t, o, Some(rep)));
    }
    let (hr, ht) = (health(a, b, &remap)?, health(a, b, &t)?);
    if hr.jumps > ht.jumps {
        return Ok((t, o, Some(rep)));
    }
    let moved = geodesic_distortion(&ga, &a.data.mass, &gb, &remap, DISTORTION_SOURCES)?;
    if moved < REVERSE_MARGIN * here {
        let rep = Repair {
            mirrored_after: hr.mirrored,
            applied: true,
            from_anchors: true,
            ..rep
        };
        return Ok((remap, o, Some(rep)));
    }
    Ok((t, o, Some(rep)))
}

/// The share of the source's mass (`mass`, one per source vertex) whose image under `u` lies
/// within [`ANCHOR_RADIUS`] (straight-line, on the target's vertices `vb`) of its image
/// under `t`.
fn kept_share(mass: &[f64], vb: &[[f64; 3]], t: &[usize], u: &[usize]) -> f64 {
    let r2 = ANCHOR_RADIUS * ANCHOR_RADIUS;
    let (mut near, mut all) = (0.0, 0.0);
    for ((&m, &i), &j) in mass.iter().zip(t).zip(u) {
        let (p, q) = (vb[i], vb[j]);
        let d2: f64 = (0..3).map(|c| (p[c] - q[c]) * (p[c] - q[c])).sum();
        if d2 < r2 {
            near += m;
        }
        all += m;
    }
    if all > 0.0 {
        near / all
    } else {
        0.0
    }
}

/// One direction of [`vertex_map_refined`]: the network's map, repaired or refined.
fn one_way(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    r: Refinement,
) -> Result<(Vec<usize>, PairOutput, Option<Repair>)> {
    let (mut t, o) = network_map(a, b, d)?;
    if a.data.n().max(b.data.n()) > REFINE_MAX_VERTICES {
        return Ok((t, o, None));
    }
    if r.repair {
        let h = health(a, b, &t)?;
        if h.looks_broken(a.data.n(), b.data.n()) {
            let (t, rep) = repair_map(a, b, t, h)?;
            return Ok((t, o, Some(rep)));
        }
    }
    if r.zoomout {
        refine_zoomout(a, b, &mut t, ZOOMOUT)?;
    }
    Ok((t, o, None))
}

fn health(a: &Prepared, b: &Prepared, t: &[usize]) -> Result<MapHealth> {
    map_health(
        &a.data.vertices,
        &a.data.faces,
        &b.data.vertices,
        &b.data.faces,
        t,
    )
}

/// ZoomOut of `t` with `(k_init, k_final, step)` (the final size capped by both spectra).
fn refine_zoomout(
    a: &Prepared,
    b: &Prepared,
    t: &mut [usize],
    (k0, k1, step): (usize, usize, usize),
) -> Result<()> {
    let (ka, kb) = (a.data.evals.len(), b.data.evals.len());
    let k1 = k1.min(ka).min(kb);
    zoomout(
        &a.data.evecs,
        a.data.n(),
        ka,
        &a.data.mass,
        &b.data.evecs,
        b.data.n(),
        kb,
        t,
        k0.min(k1),
        k1,
        step,
    )
}

/// The orientation repair of the network's map `raw` (health `h`).
fn repair_map(
    a: &Prepared,
    b: &Prepared,
    raw: Vec<usize>,
    h: MapHealth,
) -> Result<(Vec<usize>, Repair)> {
    // What comes from descriptors first, while no other large buffer is alive: the target's
    // symmetry and the descriptor map, independent, so side by side (one after the other
    // without threads, in this order, so the source's WKS is computed only once the
    // symmetry's buffers are gone); the target's WKS serves both.
    let p = SymmetryParams::default();
    let fm = match_params();
    let fb = shape_wks(&b.data)?;
    let db = Described {
        data: &b.data,
        pair: &b.pair,
        wks: &fb,
    };
    let (sym, d) = crate::par::join(
        2,
        || self_symmetry(db, &fm, &p),
        || -> Result<Vec<usize>> {
            let fa = shape_wks(&a.data)?;
            let da = Described {
                data: &a.data,
                pair: &a.pair,
                wks: &fa,
            };
            Ok(descriptor_map(da, db, &fm, &p)?.0)
        },
    );
    let (sym, d) = (sym?, d?);
    drop(fb);
    // Every candidate is compared as refined by the same ZoomOut: the network's map itself,
    // its repair and the repaired descriptor map. The network's and the descriptor map's
    // rounds are independent: side by side.
    let (network, described) = crate::par::join(
        2,
        || -> Result<_> {
            let mut zoomed = raw.clone();
            refine_zoomout(a, b, &mut zoomed, REPAIR_ZOOMOUT)?;
            let h0 = health(a, b, &zoomed)?;
            let (t, cur, rounds, flipped) = symmetry_rounds(a, b, zoomed, h0, &sym)?;
            Ok((t, h0, cur, rounds, flipped))
        },
        || -> Result<_> {
            let dh0 = health(a, b, &d)?;
            symmetry_rounds(a, b, d, dh0, &sym)
        },
    );
    let (t, h0, cur, rounds, flipped) = network?;
    let (d, dh, d_rounds, d_flipped) = described?;
    let rep = Repair {
        mirrored_before: h.mirrored,
        mirrored_after: cur.mirrored,
        rounds,
        flipped,
        applied: true,
        from_descriptors: false,
        from_reverse: false,
        from_anchors: false,
    };
    // The repaired network map counts only if it scores better than the network's map
    // refined alone; then the descriptor map, repaired the same way, replaces whichever
    // stands if it scores better still (score: `mirrored + 10·jumps`) and tears no more
    // than the network's map, as it came or as it stands.
    let repaired = rounds > 0 && repair_score(&cur) < repair_score(&h0);
    let network = if repaired { cur } else { h0 };
    let tears_at_most = h.jumps.max(network.jumps);
    // The map handed over gets its last ZoomOut, on the whole spectrum.
    let finish = |mut t: Vec<usize>, rep: Repair| -> Result<(Vec<usize>, Repair)> {
        refine_zoomout(a, b, &mut t, ZOOMOUT)?;
        let mirrored_after = health(a, b, &t)?.mirrored;
        Ok((
            t,
            Repair {
                mirrored_after,
                ..rep
            },
        ))
    };
    if dh.jumps <= tears_at_most && repair_score(&dh) < repair_score(&network) {
        let rep = Repair {
            rounds: d_rounds,
            flipped: d_flipped,
            from_descriptors: true,
            ..rep
        };
        return finish(d, rep);
    }
    if !repaired {
        // The network's map stands, refined as it was compared: a flagged map is never
        // handed over raw, with or without `Refinement::zoomout`.
        let rep = Repair {
            applied: false,
            ..rep
        };
        return finish(raw, rep);
    }
    finish(t, rep)
}

/// Up to [`REPAIR_ROUNDS`] rounds on a refined map `t` of health `cur`: its reversed part (the per-vertex
/// orientation low-passed on [`REPAIR_SMOOTH`] eigenfunctions) goes through the target's
/// symmetry `sym` and the map through ZoomOut again; a round is kept only when it lowers the
/// mirrored share. Returns the map, its health, the rounds kept and the vertices they flipped.
fn symmetry_rounds(
    a: &Prepared,
    b: &Prepared,
    mut t: Vec<usize>,
    mut cur: MapHealth,
    sym: &[usize],
) -> Result<(Vec<usize>, MapHealth, usize, usize)> {
    let (mut rounds, mut flipped_all) = (0, 0);
    let ld = a.data.evals.len();
    for _ in 0..REPAIR_ROUNDS {
        let o = vertex_orientation(
            &a.data.vertices,
            &a.data.faces,
            &b.data.vertices,
            &b.data.faces,
            &t,
        )?;
        let smooth = low_pass(&a.data.evecs, ld, &a.data.mass, &o, REPAIR_SMOOTH);
        let (mut t2, flipped) = repair_with_symmetry(&t, &smooth, sym)?;
        if flipped == 0 {
            break;
        }
        refine_zoomout(a, b, &mut t2, REPAIR_ZOOMOUT)?;
        let h2 = health(a, b, &t2)?;
        if h2.mirrored >= cur.mirrored {
            break;
        }
        t = t2;
        cur = h2;
        rounds += 1;
        flipped_all += flipped;
    }
    Ok((t, cur, rounds, flipped_all))
}

/// The network's map, as the functional map gives it.
fn network_map(a: &Prepared, b: &Prepared, d: usize) -> Result<(Vec<usize>, PairOutput)> {
    let fm = match_params();
    let o = pair_loss(&a.pair, &b.pair, &a.features, &b.features, d, &fm, None)?;
    let (ka, kb) = (a.data.evals.len(), b.data.evals.len());
    let t = map_from_fmap(
        &a.data.evecs,
        a.data.n(),
        ka,
        &b.data.evecs,
        b.data.n(),
        kb,
        &o.c,
        fm.k,
    )?;
    Ok((t, o))
}
