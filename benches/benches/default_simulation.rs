//! The default simulation end to end (DESIGN §8: ≥ 200× real time with logging): the embedded
//! scenario (UR5 + Panda carrying a 3 kg box for 6 s, 500 Hz control, RK4), exactly as
//! `closedchain simulate` runs it, with its MCAP log at 100 Hz and without a log.
//!
//! One iteration is a whole run (6 simulated seconds); the real-time factor is 6 s divided by
//! the time criterion reports. The log goes to criterion's target directory and is replaced
//! by each iteration.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use cc_core::io::log::McapLog;
use cc_core::io::run::run;
use cc_core::io::sample::SampleSink;
use cc_core::io::scenario::Scenario;
use criterion::{Criterion, criterion_group, criterion_main};

fn default_simulation(c: &mut Criterion) {
    let sc = Scenario::default_scenario().expect("the embedded scenario loads");
    let urdfs: Vec<(String, Vec<u8>)> = sc.urdfs.iter().map(|(n, t)| (n.clone(), t.as_bytes().to_vec())).collect();
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench_default.mcap");
    let stop = AtomicBool::new(false);
    let mut group = c.benchmark_group("default");
    group.sample_size(10).measurement_time(Duration::from_secs(8));

    group.bench_function("simulate_with_log", |b| {
        b.iter(|| {
            let mut log = McapLog::create(&path, &sc.truth, &sc.text, &urdfs).expect("the log opens");
            let summary = run(&sc, None, Some(&mut log as &mut dyn SampleSink), &stop, &mut |_| {});
            assert!(summary.stopped.is_none(), "{:?}", summary.stopped);
            summary.steps
        })
    });
    group.bench_function("simulate_without_log", |b| {
        b.iter(|| {
            let summary = run(&sc, None, None, &stop, &mut |_| {});
            assert!(summary.stopped.is_none(), "{:?}", summary.stopped);
            summary.steps
        })
    });
    group.finish();
}

criterion_group!(benches, default_simulation);
criterion_main!(benches);
