//! Learn your own system: a `Sul` in Rust, learned with L# and written as DOT.
//!
//! The system is a small publish/subscribe client, written as ordinary Rust code with state in
//! fields — enap never sees its insides, only what `step` returns. L# learns it as a Mealy
//! machine; the equivalence oracle is a chain, as `enap learn active`'s default: random Wp tests
//! (seeded), then the Wp-method one state deeper than the hypothesis. `run_sul` numbers the
//! client's output strings as they come in: the learner, its cache and the oracle work on the
//! numbers (`Mealy<String, SymbolIdx>`), and the machine comes back with the strings.
//!
//! Run: `cargo run --example my_sul -- client.dot` (the book's tutorial "Learn your own
//! system"; the path is where the learned model goes, default `client.dot`).

use enap::automata::{Alphabet, DetMachine, Mealy, SymbolIdx};
use enap::io::{save_model, AnyModel};
use enap::learn::{Experiment, LSharp, LSharpConfig, OracleChain, RandomWpOracle, Sul, SulError, WpMethodOracle};

/// The system under learning: a client that must connect before it subscribes, and receives
/// its own messages back only while subscribed.
#[derive(Debug, Default)]
struct Client {
    connected: bool,
    subscribed: bool,
}

impl Sul for Client {
    type Input = String;
    type Output = String;

    /// Back to the initial state before every query.
    fn pre(&mut self) {
        *self = Client::default();
    }

    /// One input in, one output out.
    fn step(&mut self, input: &String) -> Result<String, SulError> {
        let out = match (input.as_str(), self.connected, self.subscribed) {
            ("connect", false, _) => {
                self.connected = true;
                "connack"
            }
            ("connect", true, _) => "error",
            ("subscribe", true, _) => {
                self.subscribed = true;
                "suback"
            }
            ("publish", true, true) => "message",
            ("publish", true, false) => "puback",
            ("disconnect", true, _) => {
                *self = Client::default();
                "closed"
            }
            ("subscribe" | "publish" | "disconnect", false, _) => "error",
            (other, _, _) => return Err(SulError::new(format!("unknown input `{other}`"))),
        };
        Ok(out.to_string())
    }
}

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "client.dot".to_string());
    let inputs: Alphabet<String> =
        ["connect", "subscribe", "publish", "disconnect"].map(String::from).into_iter().collect();

    let learner = LSharp::<Mealy<String, SymbolIdx>>::new(inputs, LSharpConfig::default());
    let oracle = OracleChain::new().with(RandomWpOracle::per_state(100, 7)).with(WpMethodOracle::new(1));
    let outcome =
        Experiment::builder(learner, oracle).run_sul(Client::default()).expect("the client answers every input");

    let model: Mealy = outcome.hypothesis;
    println!(
        "learned {} states with {} membership queries and {} equivalence queries",
        model.num_states(),
        outcome.stats.membership_queries,
        outcome.stats.equivalence_queries
    );
    // Disconnected, connected, subscribed: three states, every input defined in each.
    assert_eq!(model.num_states(), 3);
    save_model(&AnyModel::Mealy(model), out.as_ref()).expect("write the learned model");
    println!("wrote {out}");
}
