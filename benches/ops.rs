//! Benchmarks of `automata::ops` on random machines: `cargo bench --bench ops`.

use divan::Bencher;
use enap::automata::ops::{
    characterization_set, find_separating_word, minimize, random_dfa, random_mealy, separating_family,
};
use enap::automata::{DetMachine, Mealy, StateId};

fn main() {
    divan::main();
}

/// A random minimal Mealy machine, each state tripled (copies point to random copies).
fn tripled(n: usize) -> Mealy<String, String> {
    let m = random_mealy(n, 5, 3, 1).unwrap();
    let k = m.inputs().len();
    let mut tr = Vec::with_capacity(3 * n * k);
    for copy in 0..3u32 {
        for s in m.states() {
            for i in m.inputs().indices() {
                let (t, o) = m.transition(s, i).unwrap();
                let c = (copy + s.0 + i.0) % 3;
                tr.push(Some((StateId(c * n as u32 + t.0), o)));
            }
        }
    }
    Mealy::from_parts(m.inputs().clone(), m.outputs().clone(), StateId(0), tr, vec![]).unwrap()
}

#[divan::bench(args = [1000, 10_000, 100_000])]
fn random_mealy_5_inputs(n: usize) {
    divan::black_box(random_mealy(n, 5, 3, 7).unwrap());
}

#[divan::bench(args = [1000, 10_000])]
fn random_dfa_2_inputs(n: usize) {
    divan::black_box(random_dfa(n, 2, 7).unwrap());
}

#[divan::bench(args = [1000, 10_000, 100_000])]
fn minimize_tripled_mealy(bencher: Bencher, n: usize) {
    let m = tripled(n);
    bencher.bench(|| divan::black_box(minimize(&m)));
}

#[divan::bench(args = [1000, 10_000])]
fn separating_word_of_tripled_vs_minimal(bencher: Bencher, n: usize) {
    let m = tripled(n);
    let min = random_mealy(n, 5, 3, 1).unwrap();
    bencher.bench(|| divan::black_box(find_separating_word(&m, &min).unwrap()));
}

#[divan::bench(args = [1000, 10_000])]
fn w_set_of_random_mealy(bencher: Bencher, n: usize) {
    let m = random_mealy(n, 5, 3, 3).unwrap();
    bencher.bench(|| divan::black_box(characterization_set(&m)));
}

#[divan::bench(args = [1000])]
fn separating_family_of_random_mealy(bencher: Bencher, n: usize) {
    let m = random_mealy(n, 5, 3, 3).unwrap();
    bencher.bench(|| divan::black_box(separating_family(&m)));
}
