//! The campaign tool end to end on a short WPL mission (takeoff to 10 m, 40 m north at 5 m/s and
//! back, ≈ 40 s): a 2-thread campaign gives per seed the records of single-thread runs, bit for
//! bit; a failing run prints one line whose replay command reproduces its record exactly; a
//! stopped campaign resumes without flying a recorded seed again; GPS faults and the 100 Hz
//! controllers reach the run.

use akro_verify::{fly, run_campaign, Distribution, Mission, RunRecord};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_akro-verify");

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name).to_string_lossy().into_owned()
}

fn short() -> Mission {
    Mission::load(&data("short.waypoints")).unwrap()
}

/// The campaign's distribution: ±20 % plants, 0–6 m/s wind from anywhere, light turbulence,
/// a 5 m floor (the mission flies at 10 m).
fn dist() -> Distribution {
    Distribution { wind_mps: "0..6".parse().unwrap(), turbulence: akro_verify::TurbulenceLevel::Light, floor_m: 5.0, ..Default::default() }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("akro-verify-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Lines of a JSON-lines file by seed (the raw text: compared bit for bit).
fn lines_by_seed(path: &Path) -> BTreeMap<u64, String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| (serde_json::from_str::<RunRecord>(l).unwrap().seed, l.to_string()))
        .collect()
}

fn verify(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

#[test]
fn two_threads_give_the_single_thread_records_bit_for_bit() {
    let (m, d) = (short(), dist());
    let seeds = [3u64, 4, 5, 6];
    let mut pooled = BTreeMap::new();
    let wall = run_campaign(&m, &d, &seeds, 2, |f| {
        pooled.insert(f.record.seed, serde_json::to_string(&f.record).unwrap());
    })
    .unwrap();
    assert_eq!(pooled.len(), 4);
    for s in seeds {
        let alone = serde_json::to_string(&fly(&m, &d, s).record).unwrap();
        assert_eq!(pooled[&s], alone, "seed {s}");
    }
    let recs: Vec<RunRecord> = pooled.values().map(|l| serde_json::from_str(l).unwrap()).collect();
    println!("4 runs on 2 threads in {wall:.2} s; lowest points {:?} m", recs.iter().map(|r| r.min_agl_m.unwrap()).collect::<Vec<_>>());
    for r in &recs {
        assert!(r.ok, "{r:?}");
        // Wind and plants differ per seed; the records say what was drawn.
        assert!((0.0..=6.0).contains(&r.draw.wind_m_s) && r.draw.turbulence_w20_m_s == Some(7.7));
        let (low, rms) = (r.min_agl_m.unwrap(), r.path_rms_m.unwrap());
        assert!(low > 8.0 && low < 10.5, "lowest {low} m of a 10 m mission");
        assert!(rms < 3.0, "path RMS {rms} m");
        assert!(r.duration_s.unwrap() > 25.0 && r.duration_s.unwrap() < 80.0);
    }
    assert!(recs.windows(2).any(|w| w[0].min_agl_m != w[1].min_agl_m), "different seeds, different flights");

    // The binary's file: the same lines as the library's (jobs 2 and jobs 1).
    let (a, b) = (tmp("jobs2.jsonl"), tmp("jobs1.jsonl"));
    let common = ["--seed0", "3", "--runs", "4", "--wind-mps", "0..6", "--turbulence", "light", "--floor-m", "5"];
    for (out, jobs) in [(&a, "2"), (&b, "1")] {
        let o = verify(&[&[data("short.waypoints").as_str()], &common[..], &["--jobs", jobs, "--out", out.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("verdict: PASS: 4/4"), "{text}");
    }
    assert_eq!(lines_by_seed(&a), lines_by_seed(&b));
    assert_eq!(lines_by_seed(&a), pooled);
}

#[test]
fn a_failing_run_prints_one_line_whose_replay_is_bit_identical() {
    // The .plan's fence polygon shrunk to ±30 m: the waypoint 40 m north is outside it.
    let plan = std::fs::read_to_string(data("short.plan")).unwrap();
    let tight = plan.replace("47.3972923", "47.3974726").replace("47.3981917", "47.3980114");
    assert_ne!(plan, tight);
    let path = tmp("tight.plan");
    std::fs::write(&path, tight).unwrap();
    let out = tmp("fence.jsonl");
    let o = verify(&[path.to_str().unwrap(), "--runs", "2", "--floor-m", "5", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "a failed campaign exits 1");
    let text = String::from_utf8_lossy(&o.stdout);
    let fails: Vec<&str> = text.lines().filter(|l| l.starts_with("FAIL seed")).collect();
    assert_eq!(fails.len(), 2, "{text}");
    let recs = lines_by_seed(&out);
    for f in fails {
        assert!(f.contains("outside the fence") && f.contains("inclusion polygon 0"), "{f}");
        let cmd = f.split("; replay: ").nth(1).expect("a replay command");
        let args: Vec<&str> = cmd.split_whitespace().collect();
        assert_eq!(args[0], "akro-verify");
        let seed: u64 = args[args.iter().position(|a| *a == "--replay").unwrap() + 1].parse().unwrap();
        let r = verify(&args[1..]);
        assert_eq!(r.status.code(), Some(1));
        assert_eq!(String::from_utf8_lossy(&r.stdout).trim_end(), recs[&seed], "replay of seed {seed}");
    }
    // The unshrunk plan flies inside its fence.
    let o = verify(&[data("short.plan").as_str(), "--runs", "1", "--floor-m", "5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn a_stopped_campaign_resumes_without_flying_a_recorded_seed_again() {
    let w = data("short.waypoints");
    let (part, full) = (tmp("part.jsonl"), tmp("full.jsonl"));
    let base = [w.as_str(), "--floor-m", "5", "--jobs", "2"];
    assert!(verify(&[&base[..], &["--runs", "4", "--out", full.to_str().unwrap()]].concat()).status.success());
    assert!(verify(&[&base[..], &["--runs", "2", "--out", part.to_str().unwrap()]].concat()).status.success());
    // A campaign killed while writing leaves half a line: it is dropped and its seed flown again.
    let first_two = std::fs::read_to_string(&part).unwrap();
    std::fs::write(&part, format!("{first_two}{{\"seed\":2,\"ok\":tr")).unwrap();
    let o = verify(&[&base[..], &["--runs", "4", "--resume", "--out", part.to_str().unwrap()]].concat());
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("resuming: 2 of 4 seeds already in") && text.contains("(2 flown now"), "{text}");
    let after = std::fs::read_to_string(&part).unwrap();
    assert!(after.starts_with(&first_two), "recorded lines are kept as they were");
    let resumed: BTreeMap<u64, String> =
        after.lines().filter_map(|l| serde_json::from_str::<RunRecord>(l).ok().map(|r| (r.seed, l.to_string()))).collect();
    assert_eq!(resumed, lines_by_seed(&full));
    assert_eq!(after.lines().filter(|l| serde_json::from_str::<RunRecord>(l).is_ok()).count(), 4, "no seed twice");
}

#[test]
fn gps_faults_and_the_100_hz_controllers_reach_the_run() {
    let m = short();
    let calm = Distribution { floor_m: 5.0, ..Default::default() };
    let faulty = Distribution { gps_glitch_rate: 12.0, ..calm.clone() };
    let (a, b) = (fly(&m, &calm, 8).record, fly(&m, &faulty, 8).record);
    assert!(a.draw.gps_faults.is_empty() && !b.draw.gps_faults.is_empty(), "{:?}", b.draw);
    assert_ne!(a.path_rms_m, b.path_rms_m, "the faults change the flight");
    println!("seed 8: {} GPS faults; path RMS {:.3} m → {:.3} m; {:?}", b.draw.gps_faults.len(), a.path_rms_m.unwrap(), b.path_rms_m.unwrap(), b.reason);
    let fast = fly(&m, &Distribution { rate_hz: 100, ..calm.clone() }, 8).record;
    assert!(fast.ok, "{fast:?}");
    assert_ne!(fast.path_rms_m, a.path_rms_m);
    // A bad option is refused before anything flies.
    let o = verify(&[data("short.waypoints").as_str(), "--rate-hz", "60"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--rate-hz 60"));
    let o = verify(&["@nope"]);
    assert!(o.status.code() == Some(2) && String::from_utf8_lossy(&o.stderr).contains("no such built-in mission"));
}

/// The seeded failure of issue 19: the demo show with its aileron roll at the 29 m/s dive entry
/// (`@demo-show-roll29`) in light turbulence sinks below the 15 m floor on weak plants. Seed 15
/// (±20 % plant: mass ×1.19, lift slope ×0.86, collective gain ×0.89, heave input gain ×0.89)
/// is one: found by a 100-run campaign (3 of 100 fail, docs/verify.md), it comes within a metre
/// of the ground in the roll, and its replay gives the campaign's record bit for bit.
#[test]
fn the_29_m_s_roll_fails_on_a_weak_plant_and_replays_identically() {
    let out = tmp("roll29.jsonl");
    let dist = ["--turbulence", "light"];
    let o = verify(&[&["@demo-show-roll29", "--seeds", "15..16", "--out", out.to_str().unwrap()], &dist[..]].concat());
    assert_eq!(o.status.code(), Some(1));
    let line = lines_by_seed(&out)[&15].clone();
    let r: RunRecord = serde_json::from_str(&line).unwrap();
    println!("seed 15: {:?}; draw {:?}", r.reason, r.draw);
    assert_eq!(r.fail, Some(akro_verify::FailKind::Floor), "{r:?}");
    assert!(r.reason.as_deref().unwrap().contains("(aileron roll)"), "{:?}", r.reason);
    assert!(r.min_agl_m.unwrap() < 10.0, "{:?}", r.min_agl_m);
    assert!(r.draw.a0_f < 0.9 && r.draw.zdcol_f < 0.9, "a weak plant: {:?}", r.draw);
    let rep = verify(&[&["@demo-show-roll29", "--replay", "15"], &dist[..]].concat());
    assert_eq!(rep.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&rep.stdout).trim_end(), line);
    // The shipped show (roll entered level at 22 m/s) holds on the same plant and air.
    let ok = verify(&[&["@demo-show", "--replay", "15"], &dist[..]].concat());
    let good: RunRecord = serde_json::from_str(String::from_utf8_lossy(&ok.stdout).trim_end()).unwrap();
    assert!(good.ok && good.min_agl_m.unwrap() > 25.0, "{good:?}");
}

/// Issue 20: with `--engine-failure` a run ends in the autorotation, judged on its own figures
/// ("autorotated and landed": touchdown ≤ 1.0 m/s down, ≤ 2 m/s across, upright, disarmed), not
/// as a mission that never finished or a flight below the floor.
#[test]
fn an_engine_failure_run_is_judged_by_its_autorotation() {
    let path = tmp("ar.waypoints");
    std::fs::write(
        &path,
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t100\t1\n\
         2\t0\t3\t16\t0\t0\t0\tnan\t47.3984604\t8.545594\t100\t1\n3\t0\t3\t16\t0\t0\t0\tnan\t47.397742\t8.545594\t100\t1\n\
         4\t0\t3\t16\t0\t0\t0\tnan\t47.3984604\t8.545594\t100\t1\n5\t0\t3\t21\t0\t0\t0\tnan\t47.397742\t8.545594\t0\t1\n",
    )
    .unwrap();
    let m = Mission::load(path.to_str().unwrap()).unwrap();
    let d = Distribution { engine_failure: true, turbulence: akro_verify::TurbulenceLevel::Light, floor_m: 15.0, ..Default::default() };
    let records: Vec<RunRecord> = (1..=4).map(|s| fly(&m, &d, s).record).collect();
    let mut n_ar = 0;
    for r in &records {
        println!("seed {}: ok {} {:?}: {:?}", r.seed, r.ok, r.fail, r.reason);
        let Some(a) = r.autorotation.as_ref() else {
            // The failure drawn after the mission's end (the window is the planned duration).
            assert!(r.ok && r.finished && r.finished_s < r.draw.engine_failure_s, "seed {}: {r:?}", r.seed);
            continue;
        };
        n_ar += 1;
        assert!(r.ok && r.fail.is_none() && !r.finished, "seed {}: {r:?}", r.seed);
        assert!(a.soft() && a.detected_after_s.is_some_and(|t| t < 0.5), "seed {}: {a:?}", r.seed);
        // Home is in reach all along the 80 m legs at 100 m (in the final descent, below the
        // 15 m the entry and flare need, nothing is: straight ahead).
        assert!(a.site_error_m.is_none_or(|e| e < 60.0), "seed {}: {a:?}", r.seed);
        assert!(r.reason.as_deref().is_some_and(|w| w.contains("autorotated") && w.contains("m/s down")), "{r:?}");
    }
    assert!(n_ar >= 2, "{n_ar} of 4 runs autorotated");
    let s = akro_verify::stats::summary(&records, 15.0);
    assert!(s.starts_with("verdict: PASS: 4/4 runs finished") && s.contains(&format!("(of them {n_ar} autorotated and landed after the engine failure)")), "{s}");
    // The judgement's bounds.
    let mut a = records.iter().find_map(|r| r.autorotation.clone()).unwrap();
    a.touchdown_vz_m_s = 1.2;
    assert!(!a.soft());
}
