//! Single-arm algorithms on the shipped arms (DESIGN §8): FK, RNEA, CRBA, Jacobian, J̇q̇, and
//! the RNEA derivatives (issue 15; Pinocchio's `computeRNEADerivatives` is the peer).
//!
//! Ids are `ARM/CALL` (`ur5/rnea`, `panda/crba`). Each iteration takes the next of
//! [`cc_benches::POOL`] random states from a fixed seed, so runs compare. Every call is the
//! public, checked entry point, which runs forward kinematics itself — the same work as
//! `closedchain bench` and the Pinocchio reference in `benches/pinocchio/`.

use std::hint::black_box;

use cc_benches::{POOL, SEED, SHIPPED_ARMS, State, random_states};
use cc_core::{ArmData, ArmModel, arm};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench_arm(c: &mut Criterion, name: &str, model: &ArmModel) {
    let states: Vec<State> = random_states(model.dof(), POOL, SEED);
    let mut data = ArmData::new(model);
    let mut group = c.benchmark_group(name);
    let mut k = 0usize;
    let mut next = move || {
        k = (k + 1) % POOL;
        k
    };

    group.bench_function("fk", |b| {
        b.iter(|| {
            let s = &states[next()];
            let r = arm::kinematics::forward_kinematics(model, &mut data, black_box(&s.q));
            black_box((r.is_ok(), &data.o_m_tool));
        })
    });
    group.bench_function("rnea", |b| {
        b.iter(|| {
            let s = &states[next()];
            black_box(arm::rnea::rnea(model, &mut data, black_box(&s.q), black_box(&s.qd), black_box(&s.qdd)).is_ok());
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| {
            let s = &states[next()];
            black_box(arm::crba::crba(model, &mut data, black_box(&s.q)).is_ok());
        })
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| {
            let s = &states[next()];
            black_box(arm::jacobian::jacobian(model, &mut data, black_box(&s.q)).is_ok());
        })
    });
    group.bench_function("jdot_qdot", |b| {
        b.iter(|| {
            let s = &states[next()];
            black_box(arm::jacobian::jdot_qdot(model, &mut data, black_box(&s.q), black_box(&s.qd)).is_ok());
        })
    });
    let mut deriv = arm::rnea_derivatives::RneaDerivatives::new(model);
    group.bench_function("rnea_derivatives", |b| {
        b.iter(|| {
            let s = &states[next()];
            let r = arm::rnea_derivatives::rnea_derivatives(
                model,
                &mut data,
                &mut deriv,
                black_box(&s.q),
                black_box(&s.qd),
                black_box(&s.qdd),
                None,
            );
            black_box((r.is_ok(), &deriv.dtau_dq));
        })
    });
    group.finish();
    black_box(&data);
}

fn single_arm(c: &mut Criterion) {
    for arm in SHIPPED_ARMS {
        match arm.load() {
            Ok(model) => bench_arm(c, arm.name, &model),
            Err(e) => {
                eprintln!("cannot benchmark {}: {e}", arm.name);
                std::process::exit(1);
            }
        }
    }
}

criterion_group!(benches, single_arm);
criterion_main!(benches);
