//! Writes each simulator task's ground-truth phase automaton as DOT into a folder (default
//! `book/src/tasks`), for the book's pictures: `cargo run --example task_automata -- DIR`, then
//! `dot -Tsvg DIR/T.dot -o DIR/T.svg`.

use enap::io::dot::{to_dot, DotOptions};
use enap::io::AnyModel;
use enap::robot::sim::Task;

fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "book/src/tasks".to_string());
    std::fs::create_dir_all(&dir)?;
    for t in Task::ALL {
        let dot = to_dot(&AnyModel::Dfa(t.automaton()), &DotOptions::default());
        std::fs::write(format!("{dir}/{}.dot", t.name()), dot)?;
    }
    Ok(())
}
