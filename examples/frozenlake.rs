use enap::io::dataset::Dataset;
use enap::learn::extended::*;
fn main() {
    let data = Dataset::read("examples/data/frozenlake.jsonl").unwrap();
    for enc in ["window:1", "random-rnn", "exact"] {
        for check in [ActionCheck::Nearest, ActionCheck::Mean] {
            for seed in 0..3 {
                let cfg = ExtendedConfig {
                    encoder: enc.parse().unwrap(),
                    action_check: check,
                    record_iterations: true,
                    seed,
                    ..Default::default()
                };
                let l = learn_pmm(&data, &cfg).unwrap();
                println!(
                    "== {enc} {check:?} seed {seed}: rounds {} states {} passed {} stalled {} reps {}",
                    l.stats.rounds, l.stats.states, l.stats.eq_passed, l.stats.stalled, l.stats.representatives
                );
                for it in &l.iterations {
                    println!(
                        "  round {} reps {} states {} cex {:?}",
                        it.round,
                        it.representatives,
                        it.pmm.num_states(),
                        it.counterexample.as_ref().map(|c| (&c.prefix, c.added))
                    );
                }
                if enc != "exact" && seed == 0 {
                    print!("{}", pmm_table(&l.pmm));
                }
            }
        }
    }
}
