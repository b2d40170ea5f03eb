//! The learning side of the command line: `features` (fresh initialisation saved and
//! reloaded gives identical output), `train` (reproducible from the seed, and a resumed run
//! is bit-identical to an uninterrupted one), `match` (the map contract) and `eval`.

mod common;

use duofm_kernel::io::npz::read_npz;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn duofm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_duofm"))
        .args(args)
        .output()
        .expect("run duofm")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("duofm-learn-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The vertex indices of a map file written by `duofm match`.
fn read_map(path: &Path) -> Vec<usize> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect()
}

/// Two small closed meshes (162 and 642 vertices).
fn shapes(d: &Path) -> PathBuf {
    let sd = d.join("shapes");
    std::fs::create_dir_all(&sd).unwrap();
    for (lv, name) in [("2", "a.off"), ("3", "b.off")] {
        ok(&duofm(&[
            "demo-mesh",
            "--level",
            lv,
            "--out",
            s(&sd.join(name)),
        ]));
    }
    sd
}

#[test]
fn features_from_a_saved_initialisation_are_identical() {
    let d = dir("features");
    let m = d.join("a.off");
    ok(&duofm(&["demo-mesh", "--level", "3", "--out", s(&m)]));
    let npz = d.join("a.npz");
    ok(&duofm(&["spectrum", s(&m), "--out", s(&npz)]));
    let (f1, f2, init) = (
        d.join("f1.npz"),
        d.join("f2.npz"),
        d.join("init.safetensors"),
    );
    ok(&duofm(&[
        "features",
        s(&npz),
        "--out",
        s(&f1),
        "--seed",
        "3",
        "--save-init",
        s(&init),
    ]));
    ok(&duofm(&[
        "features",
        s(&npz),
        "--model",
        s(&init),
        "--out",
        s(&f2),
    ]));
    let a = std::fs::read(&f1).unwrap();
    assert_eq!(a, std::fs::read(&f2).unwrap());
    let arrays: std::collections::HashMap<_, _> = read_npz(&a).unwrap().into_iter().collect();
    assert_eq!(arrays["wks"].shape, vec![642, 128]);
    assert_eq!(arrays["features"].shape, vec![642, 128]);
    // A missing or broken model is a one-line error with status 2.
    let o = duofm(&["features", s(&npz), "--model", s(&m), "--out", s(&f2)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("duofm: error:"));
}

#[test]
fn training_is_reproducible_and_resume_is_exact() {
    let d = dir("train");
    let sd = shapes(&d);
    let cache = d.join("cache");
    let full = d.join("full.safetensors");
    let part = d.join("part.safetensors");
    let common = [
        "--shapes",
        s(&sd),
        "--cache",
        s(&cache),
        "--seed",
        "7",
        "--checkpoint-every",
        "2",
    ];
    let run = |out: &Path, steps: &str, resume: bool| {
        let mut a: Vec<&str> = vec!["train"];
        a.extend_from_slice(&common);
        a.extend_from_slice(&["--out", s(out), "--steps", steps]);
        if resume {
            a.push("--resume");
        }
        ok(&duofm(&a));
    };
    run(&full, "5", false);
    run(&part, "2", false);
    run(&part, "5", true);
    assert_eq!(std::fs::read(&full).unwrap(), std::fs::read(&part).unwrap());
    let log = std::fs::read_to_string(d.join("full.safetensors.log")).unwrap();
    assert_eq!(log.lines().count(), 6, "header + 5 steps:\n{log}");
    let log2 = std::fs::read_to_string(d.join("part.safetensors.log")).unwrap();
    // Every column but the elapsed seconds (the 8th): step, epoch, pair, losses and the
    // gradient norm.
    let fields = |log: &str| -> Vec<Vec<String>> {
        log.lines()
            .skip(1)
            .map(|l| {
                l.split('\t')
                    .enumerate()
                    .filter(|&(i, _)| i != 7)
                    .map(|(_, f)| f.to_string())
                    .collect()
            })
            .collect()
    };
    assert_eq!(
        fields(&log),
        fields(&log2),
        "losses of the resumed run differ"
    );
    assert!(fields(&log).iter().all(|f| f.len() == 8), "{log}");
    // The loss went down over the five steps? Not asserted (too few); but it is finite.
    for l in log.lines().skip(1) {
        let loss: f64 = l.split('\t').nth(4).unwrap().parse().unwrap();
        assert!(loss.is_finite() && loss > 0.0);
    }

    // --dropout reaches the networks: without dropout the first step's loss differs from
    // the default run's (same seed, so the same initialisation and pair), and it is
    // reproducible.
    let nodrop = [d.join("nodrop.safetensors"), d.join("nodrop2.safetensors")];
    for out in &nodrop {
        let mut a: Vec<&str> = vec!["train"];
        a.extend_from_slice(&common);
        a.extend_from_slice(&["--out", s(out), "--steps", "1", "--dropout", "0"]);
        ok(&duofm(&a));
    }
    assert_eq!(
        std::fs::read(&nodrop[0]).unwrap(),
        std::fs::read(&nodrop[1]).unwrap()
    );
    let first_loss = |log: &str| -> f64 {
        let l = log.lines().nth(1).unwrap();
        l.split('\t').nth(4).unwrap().parse().unwrap()
    };
    let log0 = std::fs::read_to_string(d.join("nodrop.safetensors.log")).unwrap();
    assert_ne!(
        first_loss(&log),
        first_loss(&log0),
        "--dropout 0 changed nothing"
    );

    // match: one target index per source vertex, in range; --color-out writes a PLY.
    let map = d.join("map.txt");
    let col = d.join("b_colored.ply");
    ok(&duofm(&[
        "match",
        s(&sd.join("b.off")),
        s(&sd.join("a.off")),
        "--model",
        s(&full),
        "--out",
        s(&map),
        "--color-out",
        s(&col),
    ]));
    let idx = read_map(&map);
    assert_eq!(idx.len(), 642);
    assert!(idx.iter().all(|&i| i < 162));
    assert!(std::fs::read(&col).unwrap().starts_with(b"ply"));
}

/// `--width` builds a narrower network that is saved, resumed and used for matching as
/// such; a contradicting `--init` and a resume without the width are refused with a clear
/// message. `--w-lap` and `--w-couple` add their terms to the logged loss (which is
/// otherwise `loss_c + loss_q`).
#[test]
fn width_and_commutativity_options_reach_the_run() {
    let d = dir("width");
    let sd = shapes(&d);
    let cache = d.join("cache");
    let narrow = d.join("narrow.safetensors");
    let base = |out: &Path| -> Vec<String> {
        [
            "train",
            "--shapes",
            s(&sd),
            "--cache",
            s(&cache),
            "--checkpoint-every",
            "1",
            "--out",
            s(out),
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    let run = |args: Vec<String>| {
        let a: Vec<&str> = args.iter().map(|a| a.as_str()).collect();
        duofm(&a)
    };
    let with = |mut v: Vec<String>, extra: &[&str]| {
        v.extend(extra.iter().map(|a| a.to_string()));
        v
    };
    ok(&run(with(
        base(&narrow),
        &["--steps", "2", "--width", "16"],
    )));
    let bytes = std::fs::read(&narrow).unwrap();
    let (net, _) = duofm_kernel::nn::DiffusionNet::from_safetensors(&bytes, 0.5).unwrap();
    assert_eq!(net.config.width, 16);
    assert_eq!(net.config.mlp_hidden, vec![16, 16]);
    assert_eq!((net.config.c_in, net.config.c_out), (128, 128));
    // Resuming needs the width again.
    let o = run(with(base(&narrow), &["--steps", "3", "--resume"]));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--width"), "{err}");
    ok(&run(with(
        base(&narrow),
        &["--steps", "3", "--resume", "--width", "16"],
    )));
    // --init sets the width; another --width contradicts it.
    let o = run(with(
        base(&d.join("x.safetensors")),
        &["--steps", "1", "--init", s(&narrow), "--width", "32"],
    ));
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("contradicts"));
    ok(&run(with(
        base(&d.join("x.safetensors")),
        &["--steps", "1", "--init", s(&narrow)],
    )));
    // The narrow model matches.
    let map = d.join("map.txt");
    ok(&duofm(&[
        "match",
        s(&sd.join("a.off")),
        s(&sd.join("b.off")),
        "--model",
        s(&narrow),
        "--out",
        s(&map),
    ]));
    let idx = read_map(&map);
    assert_eq!(idx.len(), 162);
    assert!(idx.iter().all(|&i| i < 642));

    // --w-lap, --w-couple: logged loss − loss_c − loss_q is the weight times a positive
    // term, 0 without.
    let extra = |log: &Path| -> f64 {
        let log = std::fs::read_to_string(log).unwrap();
        let f: Vec<f64> = log
            .lines()
            .nth(1)
            .unwrap()
            .split('\t')
            .map(|x| x.parse().unwrap())
            .collect();
        f[4] - f[5] - f[6]
    };
    for (w, name) in [
        (None, "nolap"),
        (Some(("--w-lap", "2.5")), "lap"),
        (Some(("--w-couple", "1.5")), "couple"),
    ] {
        let out = d.join(format!("{name}.safetensors"));
        let mut a = with(base(&out), &["--steps", "1", "--width", "16"]);
        if let Some((flag, w)) = w {
            a = with(a, &[flag, w]);
        }
        ok(&run(a));
        let e = extra(&d.join(format!("{name}.safetensors.log")));
        match w {
            None => assert!(e.abs() < 1e-5, "{e}"),
            Some(_) => assert!(e > 1e-4, "{e}"),
        }
    }
}

#[test]
fn eval_scores_faust_pairs() {
    let Some(data) = common::data_dir() else {
        return;
    };
    let d = dir("eval");
    let sd = d.join("shapes");
    std::fs::create_dir_all(&sd).unwrap();
    for n in ["tr_reg_080", "tr_reg_081"] {
        std::fs::copy(
            data.join(format!("FAUST_r/shapes_test/{n}.off")),
            sd.join(format!("{n}.off")),
        )
        .unwrap();
    }
    let o = duofm(&[
        "eval",
        "--shapes",
        s(&sd),
        "--corres",
        s(&data.join("FAUST_r/corres")),
        "--json",
        "--cache",
        s(&d.join("cache")),
    ]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["n_pairs"], 2);
    let e = v["mean_error_x100"].as_f64().unwrap();
    let m = v["mean_mirror_fraction"].as_f64().unwrap();
    println!("shipped model on 080↔081: error ×100 {e:.3}, mirror fraction {m:.4}");
    assert!(e.is_finite() && e > 0.0 && e < 50.0);
    assert!((0.0..=1.0).contains(&m));
}

/// Every file under `d` with its bytes, sorted by path: a folder's whole content.
fn snapshot(d: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let e = e.unwrap().path();
            if e.is_dir() {
                stack.push(e);
            } else {
                v.push((e.clone(), std::fs::read(&e).unwrap()));
            }
        }
    }
    v.sort();
    v
}

/// Makes every file under `d`, and `d` itself, read-only (or writable again).
fn set_readonly(d: &Path, ro: bool) {
    for p in std::iter::once(d.to_path_buf()).chain(snapshot(d).into_iter().map(|(p, _)| p)) {
        let mut perm = std::fs::metadata(&p).unwrap().permissions();
        perm.set_readonly(ro);
        std::fs::set_permissions(&p, perm).unwrap();
    }
}

#[test]
fn training_leaves_a_read_only_shapes_folder_unchanged() {
    let d = dir("readonly");
    let sd = shapes(&d);
    let before = snapshot(&sd);
    set_readonly(&sd, true);
    let xdg = d.join("xdg");
    let train = |xdg: &Path, out: &str| {
        Command::new(env!("CARGO_BIN_EXE_duofm"))
            .args(["train", "--shapes", s(&sd), "--steps", "1"])
            .args(["--out", s(&d.join(out))])
            .env("XDG_CACHE_HOME", xdg)
            .output()
            .expect("run duofm")
    };
    // Without --cache the precomputations go to $XDG_CACHE_HOME/duofm, and the run says so.
    let o = train(&xdg, "a.safetensors");
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    let cache = xdg.join("duofm");
    assert!(
        err.contains(s(&cache)),
        "the cache's place is not named:\n{err}"
    );
    let entries = std::fs::read_dir(&cache).unwrap().count();
    assert_eq!(entries, 2, "one entry per shape in {}", cache.display());
    // `duofm cache` finds them, and `--clear` removes them and nothing else.
    let c = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_duofm"))
            .arg("cache")
            .args(extra)
            .env("XDG_CACHE_HOME", &xdg)
            .output()
            .unwrap();
        ok(&o);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    std::fs::write(cache.join("keep.txt"), "not ours").unwrap();
    assert!(c(&[]).contains("2 entries"), "{}", c(&[]));
    assert!(c(&["--clear"]).contains("removed 2 entries"));
    assert_eq!(snapshot(&cache).len(), 1, "only keep.txt is left");
    // A cache that cannot be written (its parent is a file) does not stop training.
    let blocked = d.join("file");
    std::fs::write(&blocked, "x").unwrap();
    let o = train(&blocked, "b.safetensors");
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("going on without caching"), "{err}");
    set_readonly(&sd, false);
    assert!(
        before == snapshot(&sd),
        "training wrote into the shapes folder"
    );
}

/// `duofm match A B --json`: stdout and `MAP.health.json` hold the same report.
fn match_report(
    d: &Path,
    (a, b): (&Path, &Path),
    model: Option<&Path>,
    name: &str,
) -> (serde_json::Value, String) {
    let map = d.join(format!("{name}.txt"));
    let mut args = vec!["match", s(a), s(b), "--out", s(&map), "--json"];
    if let Some(m) = model {
        args.extend(["--model", s(m)]);
    }
    let o = duofm(&args);
    ok(&o);
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let file: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join(format!("{name}.txt.health.json"))).unwrap())
            .unwrap();
    assert_eq!(out["health"], file, "stdout and the file disagree");
    assert_eq!(out["map"], s(&map));
    for k in [
        "orientation_kept",
        "mirrored",
        "collapsed",
        "coverage",
        "jumps",
    ] {
        let x = file[k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&x), "{k} = {x}");
    }
    for k in ["stretch_median", "loss_c", "loss_lap"] {
        assert!(file[k].as_f64().unwrap() >= 0.0, "{k}");
    }
    (file, String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn every_match_reports_its_health() {
    let d = dir("health");
    let sd = shapes(&d);
    let (a, b) = (sd.join("a.off"), sd.join("b.off"));
    let c = d.join("c.off");
    ok(&duofm(&["demo-mesh", "--level", "4", "--out", s(&c)]));
    // The shipped model matches the demo mesh to a finer copy of itself (642 → 2 562
    // vertices): healthy, although it can reach only a quarter of the target's vertices.
    // (A map name with a quote and a backslash tests the JSON's string escapes.)
    let (h, err) = match_report(&d, (&b, &c), None, "good \"q\" \\");
    assert!(err.contains("duofm: health: orientation kept"), "{err}");
    assert_eq!(h["ok"], true, "{h}");
    assert!(h["mirrored"].as_f64().unwrap() < 0.1, "{h}");
    assert!(!err.contains("warning"), "{err}");
    // A network that was never trained, from the finer mesh to the coarsest (642 → 162),
    // tears the map apart, and the report says so.
    let npz = d.join("b.npz");
    ok(&duofm(&["spectrum", s(&b), "--out", s(&npz)]));
    let init = d.join("init.safetensors");
    ok(&duofm(&[
        "features",
        s(&npz),
        "--out",
        s(&d.join("f.npz")),
        "--seed",
        "3",
        "--save-init",
        s(&init),
    ]));
    // The default run sends such a broken map through the orientation repair and says
    // what it did.
    let (h, err) = match_report(&d, (&b, &a), Some(&init), "random");
    let r = &h["repair"];
    assert!(r["mirrored_before"].as_f64().is_some(), "{h}");
    assert!(r["rounds"].as_u64().is_some(), "{h}");
    assert!(r["applied"].as_bool().is_some(), "{h}");
    assert!(err.contains("repair"), "{err}");
    // The raw map (`--no-repair --no-zoomout`) is flagged, with one warning line per figure.
    let raw = d.join("raw.txt");
    let o = duofm(&[
        "match",
        s(&b),
        s(&a),
        "--out",
        s(&raw),
        "--json",
        "--model",
        s(&init),
        "--no-repair",
        "--no-zoomout",
    ]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let h = &out["health"];
    assert!(h["repair"].is_null(), "{out}");
    assert_eq!(h["ok"], false, "{h}");
    let w = h["warnings"].as_array().unwrap();
    assert!(!w.is_empty());
    for w in w {
        assert!(
            err.contains(&format!("duofm: warning: {}", w.as_str().unwrap())),
            "{err}"
        );
    }
}

/// `duofm match --adapt N`: N steps, progress and per-step time on stderr, the steps in the
/// JSON, and the same map again for the same seed (another seed gives other weights).
#[test]
fn adaptation_is_reproducible_and_reported() {
    let d = dir("adapt");
    let sd = shapes(&d);
    let (a, b) = (sd.join("a.off"), sd.join("b.off"));
    let run = |name: &str, seed: &str| {
        let map = d.join(format!("{name}.txt"));
        let o = duofm(&[
            "match",
            s(&b),
            s(&a),
            "--out",
            s(&map),
            "--json",
            "--adapt",
            "3",
            "--adapt-seed",
            seed,
        ]);
        ok(&o);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(err.contains("adapting 3/3"), "{err}");
        assert!(err.contains("a step, with the Q term"), "{err}");
        let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let ad = &out["adapt"];
        assert_eq!(ad["steps"], 3, "{out}");
        assert_eq!(ad["with_q"], true, "{out}");
        for k in ["loss_before", "loss_after", "seconds_per_step"] {
            assert!(ad[k].as_f64().is_some_and(f64::is_finite), "{k}: {out}");
        }
        (
            std::fs::read(&map).unwrap(),
            ad["loss_after"].as_f64().unwrap(),
        )
    };
    let (m1, l1) = run("one", "5");
    let (m2, l2) = run("two", "5");
    assert_eq!((&m1, l1), (&m2, l2), "the same seed gave another result");
    let (_, l3) = run("three", "6");
    assert_ne!(l1, l3, "another seed gave the same weights");
    // Without --adapt there is no adaptation object.
    let o = duofm(&[
        "match",
        s(&b),
        s(&a),
        "--out",
        s(&d.join("p.txt")),
        "--json",
    ]);
    ok(&o);
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(out["adapt"].is_null(), "{out}");
}

#[test]
fn large_meshes_are_simplified_matched_and_lifted_back() {
    // A 10 242-vertex mesh against itself with a working resolution of 500 (meshes above
    // 5 000 vertices are simplified): one index per vertex of the full mesh, and since both
    // sides are the same mesh, nearly every vertex lands on or next to itself.
    let d = dir("multires");
    let m = d.join("m.off");
    ok(&duofm(&["demo-mesh", "--level", "5", "--out", s(&m)]));
    let map = d.join("map.txt");
    let o = duofm(&[
        "match",
        s(&m),
        s(&m),
        "--out",
        s(&map),
        "--working-vertices",
        "500",
        "--json",
    ]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["working_vertices"], serde_json::json!([500, 500]));
    let t = read_map(&map);
    assert_eq!(t.len(), 10242);
    let mesh = common::read(&m).mesh;
    let p = mesh.vertices();
    let edge = 4.0 * (4.0 * std::f64::consts::PI / 20480.0).sqrt();
    let near = (0..t.len())
        .filter(|&i| {
            let q = p[t[i]];
            ((0..3).map(|c| (q[c] - p[i][c]).powi(2)).sum::<f64>()).sqrt() < edge
        })
        .count();
    assert!(
        near as f64 > 0.95 * t.len() as f64,
        "{near} of {} near",
        t.len()
    );
    // With the working resolution off, the full mesh is matched as it is: the identity.
    let o = duofm(&[
        "match",
        s(&m),
        s(&m),
        "--out",
        s(&map),
        "--working-vertices",
        "0",
    ]);
    ok(&o);
    assert!(read_map(&map).iter().enumerate().all(|(i, &j)| i == j));
}

#[test]
fn demo_matches_its_default_pair_closely() {
    // `duofm demo` is the first thing a newcomer runs: the shipped model, the default
    // refinement, the bundled figure in two poses. Its printed error (×100, geodesic on the
    // unit-area target) must stay a good match, and the files it names must exist.
    let d = dir("demo");
    let o = duofm(&["demo", "--out-dir", s(&d)]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    let err: f64 = out
        .split("= ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no error in {out:?}"));
    assert!(err <= 2.0, "duofm demo's error ×100 is {err}");
    for f in ["demo_a.off", "demo_b.off", "map.txt", "demo_b_colored.ply"] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    assert_eq!(read_map(&d.join("map.txt")).len(), 2562);
}

#[test]
fn the_repair_is_decided_on_the_networks_own_map() {
    // The health report that decides on the repair is the network's map's, before any
    // ZoomOut: a flagged pair gets the same repaired map with or without `--no-zoomout`,
    // and a healthy one the refined network map (the default, also asked by `--zoomout`),
    // whatever the repair setting.
    let d = dir("decided");
    ok(&duofm(&["demo", "--out-dir", s(&d)]));
    let run = |a: &Path, b: &Path, name: &str, extra: &[&str]| {
        let map = d.join(format!("{name}.txt"));
        let mut args = vec!["match", s(a), s(b), "--out", s(&map), "--json"];
        args.extend(extra);
        let o = duofm(&args);
        ok(&o);
        let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (read_map(&map), out["health"]["repair"].clone())
    };
    let (a, b) = (d.join("demo_a.off"), d.join("demo_b.off"));
    let (plain, rp) = run(&a, &b, "plain", &["--no-zoomout"]);
    let (zoomed, rz) = run(&a, &b, "zoomed", &[]);
    assert_eq!(
        rp["applied"], true,
        "the bundled pair's map is repaired: {rp}"
    );
    assert_eq!(rp, rz);
    assert!(plain == zoomed, "ZoomOut changed the repaired map");
    let Some(data) = common::data_dir() else {
        return;
    };
    let f = data.join("FAUST_r/shapes_test");
    let (a, b) = (f.join("tr_reg_080.off"), f.join("tr_reg_081.off"));
    let (raw, r0) = run(&a, &b, "raw", &["--no-zoomout"]);
    let (zoomed, rz) = run(&a, &b, "healthy-zoomed", &[]);
    let (asked, _) = run(&a, &b, "healthy-asked", &["--zoomout"]);
    let (bare, _) = run(&a, &b, "healthy-bare", &["--no-repair"]);
    assert!(
        r0.is_null() && rz.is_null(),
        "080 → 081 looks healthy: {r0}"
    );
    assert!(zoomed == bare, "the repair touched a healthy map");
    assert!(zoomed == asked, "--zoomout is not the default");
    assert!(zoomed != raw, "ZoomOut left the map as it was");
}

/// `duofm eval --json` of one TOSCA_r pair with the shipped model and the default match: its
/// row of `pairs` (`None` when the benchmark data is absent outside CI).
fn eval_tosca_pair(name: &str, a: &str, b: &str) -> Option<serde_json::Value> {
    let data = common::data_dir()?;
    let d = dir(name);
    std::fs::create_dir_all(&d).unwrap();
    let pairs = d.join("pairs.txt");
    std::fs::write(&pairs, format!("{a}\t{b}\n")).unwrap();
    let o = duofm(&[
        "eval",
        "--shapes",
        s(&data.join("TOSCA_r/off")),
        "--corres",
        s(&data.join("TOSCA_r/corres")),
        "--pairs",
        s(&pairs),
        "--json",
        "--cache",
        s(&d.join("cache")),
    ]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    Some(v["pairs"][0].clone())
}

#[test]
fn a_flagged_map_that_zoomout_makes_healthy_is_kept() {
    // TOSCA_r dog2 → dog7: the network's map is flagged (torn), yet refined by ZoomOut it is
    // right (3.1). The repair compares its candidates with the network's map refined by the
    // same ZoomOut, so it keeps that map instead of the descriptor map (10.7, 15 % of the
    // points on the mirror side), which only the raw network map's health made look better.
    let Some(p) = eval_tosca_pair("flagged_kept", "dog2", "dog7") else {
        return;
    };
    let rep = &p["health"]["repair"];
    assert_eq!(rep["applied"], false, "{p}");
    let e = p["error_x100"].as_f64().unwrap();
    assert!(e < 5.0, "dog2 → dog7: error ×100 {e}");
}

#[test]
fn a_leg_swap_is_matched_the_other_way() {
    // TOSCA_r michael12 → michael9: the network swaps the legs (michael9 kicks high) and
    // twists them, so orientation is kept and neither the symmetry repair nor the descriptor
    // map helps (35.1); matched michael9 → michael12 it is right. The map still looks broken
    // after the repair, so the pair is matched the other way and turned around, and that map
    // distorts geodesic distances less.
    let Some(p) = eval_tosca_pair("leg_swap", "michael12", "michael9") else {
        return;
    };
    let rep = &p["health"]["repair"];
    assert_eq!(rep["from_reverse"], true, "{p}");
    assert_eq!(rep["applied"], true, "{p}");
    let e = p["error_x100"].as_f64().unwrap();
    assert!(e < 5.0, "michael12 → michael9: error ×100 {e}");
}

#[test]
fn a_swapped_leg_is_set_right_from_the_consistent_anchors() {
    // TOSCA_r michael7 → michael9: one leg is misplaced whichever way the pair is matched
    // (16.8); the rest of the map keeps the geodesic distances between its farthest-point
    // anchors, and the remap from those anchors sets the leg right.
    let Some(p) = eval_tosca_pair("anchors", "michael7", "michael9") else {
        return;
    };
    let rep = &p["health"]["repair"];
    assert_eq!(rep["from_anchors"], true, "{p}");
    let e = p["error_x100"].as_f64().unwrap();
    assert!(e < 5.0, "michael7 → michael9: error ×100 {e}");
}

#[test]
fn pairs_above_the_refinement_limit_get_the_networks_map() {
    // Above `matching::REFINE_MAX_VERTICES` (10 000 working vertices) ZoomOut is quadratic
    // (half a minute at 28k): the default hands over the network's map, as `--no-zoomout` does.
    let d = dir("refine_limit");
    ok(&duofm(&["demo", "--level", "5", "--out-dir", s(&d)]));
    let (a, b) = (d.join("demo_a.off"), d.join("demo_b.off"));
    let run = |name: &str, extra: &[&str]| {
        let map = d.join(format!("{name}.txt"));
        let mut args = vec!["match", s(&a), s(&b), "--out", s(&map), "--json"];
        args.extend(extra);
        let o = duofm(&args);
        ok(&o);
        let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(out["working_vertices"][0], 10242, "{out}");
        assert!(out["health"]["repair"].is_null(), "{out}");
        assert_eq!(out["zoomout"], false, "{out}");
        read_map(&map)
    };
    assert!(
        run("default", &[]) == run("bare", &["--no-zoomout"]),
        "ZoomOut ran on a pair above the limit"
    );
}
