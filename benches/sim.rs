//! Simulator throughput (feature observations) and a policy step.
//!
//! `cargo bench --bench sim`. The budgets: at least 1,000,000 simulator steps per second
//! per core, and a policy `act` under 50 µs.

use enap::robot::sim::{Expert, SimEnv, Task};
use enap::robot::{Env, Policy};

fn main() {
    divan::main();
}

/// 10,000 steps of a task under fixed actions (episodes restart when done).
#[divan::bench(args = [Task::PickPlace, Task::GraspRetry, Task::DrawerSequence, Task::PegInsert])]
fn step_10k(bencher: divan::Bencher, task: Task) {
    let actions: Vec<[f64; 4]> = (0..64)
        .map(|i| {
            [
                ((i * 7) % 5) as f64 * 0.4 - 0.8,
                ((i * 3) % 5) as f64 * 0.4 - 0.8,
                -0.3,
                if i % 9 < 4 { 1.0 } else { -1.0 },
            ]
        })
        .collect();
    let mut env = SimEnv::new(task);
    bencher.counter(divan::counter::ItemsCount::new(10_000usize)).bench_local(|| {
        let mut seed = 0;
        env.reset(seed);
        for i in 0..10_000 {
            let t = env.step(&actions[i % 64]).unwrap();
            if t.done {
                seed += 1;
                env.reset(seed);
            }
            divan::black_box(&t.observation);
        }
    });
}

/// One expert `act` on a recorded observation.
#[divan::bench(args = [Task::PickPlace, Task::DrawerSequence, Task::PegInsert])]
fn expert_act(bencher: divan::Bencher, task: Task) {
    let mut env = SimEnv::new(task);
    let obs = env.reset(3);
    let mut ex = Expert::new(task);
    ex.reset(3);
    bencher.bench_local(|| divan::black_box(ex.act(divan::black_box(&obs)).unwrap()));
}
