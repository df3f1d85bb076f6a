//! A system that does not answer the same word the same way ends learning with a typed
//! error that shows both traces.

use enap::automata::{Alphabet, Mealy};
use enap::learn::{Experiment, LStar, LStarConfig, OracleError, Sul, SulError, SulOracle, WpMethodOracle};

/// Answers `x` to every input in odd-numbered sessions and `y` in even ones.
struct Alternating {
    sessions: u32,
}

impl Sul for Alternating {
    type Input = char;
    type Output = String;
    fn pre(&mut self) {
        self.sessions += 1;
    }
    fn step(&mut self, _input: &char) -> Result<String, SulError> {
        Ok(if self.sessions % 2 == 1 { "x" } else { "y" }.to_string())
    }
}

#[test]
fn an_alternating_system_is_reported_with_both_traces() {
    let inputs = Alphabet::new(['a', 'b']);
    let mut learner = LStar::<Mealy<char, String>>::new(inputs.clone(), LStarConfig::default());
    let system = SulOracle::new(Alternating { sessions: 0 }, inputs.clone());
    let err = Experiment::builder(&mut learner, WpMethodOracle::new(1))
        .run(system)
        .expect_err("the system is not deterministic");
    let OracleError::NonDeterministic { input, first, second } = &err else { panic!("unexpected error {err}") };
    assert_eq!(input.len(), first.len());
    assert_eq!(input.len(), second.len());
    assert_ne!(first, second);
    assert_eq!(first.last().map(String::as_str), Some("x"));
    assert_eq!(second.last().map(String::as_str), Some("y"));
    let text = err.to_string();
    assert!(text.starts_with("the system is not deterministic: input ["), "{text}");
    assert!(text.contains("gave [x") && text.contains("later [y"), "{text}");
}

#[test]
fn through_the_interning_oracle_the_report_names_the_outputs() {
    let inputs = Alphabet::new(['a', 'b']);
    let learner = LStar::<Mealy<char, enap::automata::SymbolIdx>>::new(inputs, LStarConfig::default());
    let err = Experiment::builder(learner, WpMethodOracle::new(1))
        .run_sul(Alternating { sessions: 0 })
        .expect_err("the system is not deterministic");
    let OracleError::NonDeterministic { first, second, .. } = &err else { panic!("unexpected error {err}") };
    assert_eq!(first.last().map(String::as_str), Some("x"));
    assert_eq!(second.last().map(String::as_str), Some("y"));
    assert!(err.to_string().contains("gave [x") && err.to_string().contains("later [y"), "{err}");
}
