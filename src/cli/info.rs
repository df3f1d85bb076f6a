//! `enap info`: what a model is — type, size, alphabets, and whether it is deterministic,
//! complete and minimal.

use std::process::ExitCode;

use serde_json::{json, Map, Value};

use super::model_args::ModelInput;
use super::CliError;
use crate::automata::ops::{is_minimal, minimize};
use crate::automata::{DetMachine, Pmm};
use crate::io::AnyModel;

const EXAMPLES: &str = "\
Exit status: 0 described, 2 bad input (unreadable file, syntax error).

Examples:
  enap info examples/models/tcp_linux_client.dot
  enap info examples/models/frozenlake.json --json   # a learned PMM
  enap info first_grid.dot --type mdp   # an AALpy MDP, read as a probabilistic Mealy machine";

/// Arguments of `enap info`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// The model to describe.
    #[command(flatten)]
    pub input: ModelInput,
    /// Print one JSON object instead of text (the same facts, plus both alphabets in full).
    #[arg(long)]
    pub json: bool,
}

/// The facts `enap info` reports, in output order.
pub fn describe(model: &AnyModel) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("type".into(), json!(model.kind().name()));
    match model {
        AnyModel::Dfa(d) => {
            det_facts(&mut m, d);
            m.insert("accepting".into(), json!(d.states().filter(|&s| d.is_accepting(s)).count()));
        }
        AnyModel::Mealy(x) => det_facts(&mut m, x),
        AnyModel::Moore(x) => det_facts(&mut m, x),
        AnyModel::Pmm(p) => pmm_facts(&mut m, p),
    }
    m
}

fn symbols<S: ToString>(a: &[S]) -> Value {
    Value::Array(a.iter().map(|s| Value::String(s.to_string())).collect())
}

fn det_facts<M>(m: &mut Map<String, Value>, x: &M)
where
    M::Input: ToString,
    M::Output: ToString,
    M: DetMachine + crate::automata::ops::Quotient,
{
    let minimal = is_minimal(x);
    m.insert("states".into(), json!(x.num_states()));
    m.insert("inputs".into(), json!(x.inputs().len()));
    m.insert("outputs".into(), json!(x.outputs().len()));
    m.insert("transitions".into(), json!(x.num_transitions()));
    m.insert("initial".into(), json!(x.state_name(x.initial())));
    m.insert("deterministic".into(), json!(true));
    m.insert("complete".into(), json!(x.is_complete()));
    m.insert("minimal".into(), json!(minimal));
    let min_states = if minimal { x.num_states() } else { minimize(x).num_states() };
    m.insert("minimal_states".into(), json!(min_states));
    m.insert("input_alphabet".into(), symbols(x.inputs().symbols()));
    m.insert("output_alphabet".into(), symbols(x.outputs().symbols()));
}

fn pmm_facts(m: &mut Map<String, Value>, p: &Pmm) {
    let enabled: usize = p.state_ids().map(|s| p.enabled(s).count()).sum();
    let learned =
        p.state_ids().any(|s| p.inputs().indices().any(|i| p.distribution(s, i).iter().any(|b| b.stats.is_some())));
    let mut props: Vec<&str> = p.states().iter().flat_map(|s| s.props.iter().map(String::as_str)).collect();
    props.sort_unstable();
    props.dedup();
    m.insert("states".into(), json!(p.num_states()));
    m.insert("inputs".into(), json!(p.inputs().len()));
    m.insert("outputs".into(), json!(p.outputs().len()));
    m.insert("transitions".into(), json!(p.num_branches()));
    m.insert("initial".into(), json!(p.state(p.initial()).label));
    m.insert("deterministic".into(), json!(p.is_deterministic()));
    m.insert("complete".into(), json!(p.is_complete()));
    // Minimality (bisimulation) of probabilistic machines is not computed.
    m.insert("minimal".into(), Value::Null);
    m.insert("distributions".into(), json!(enabled));
    m.insert("propositions".into(), json!(props.len()));
    m.insert("learned".into(), json!(learned));
    m.insert("input_alphabet".into(), symbols(p.inputs().symbols()));
    m.insert("output_alphabet".into(), symbols(p.outputs().symbols()));
}

/// At most `max` symbols, then how many more.
fn list(v: &Value, max: usize) -> String {
    let items: Vec<&str> = v.as_array().map(|a| a.iter().filter_map(Value::as_str).collect()).unwrap_or_default();
    if items.is_empty() {
        return "-".to_string();
    }
    let mut s = items.iter().take(max).copied().collect::<Vec<_>>().join(", ");
    if items.len() > max {
        s.push_str(&format!(", ... ({} more)", items.len() - max));
    }
    s
}

fn yes_no(v: &Value) -> &'static str {
    match v.as_bool() {
        Some(true) => "yes",
        Some(false) => "no",
        None => "not computed for probabilistic machines",
    }
}

/// The text form of [`describe`].
pub fn render_text(model: &AnyModel, path: &str) -> String {
    let f = describe(model);
    let num = |k: &str| f.get(k).map(|v| v.to_string()).unwrap_or_default();
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{:<15}{v}\n", format!("{k}:")));
    line("model", path.to_string());
    line("type", f["type"].as_str().unwrap_or_default().to_string());
    line("states", num("states"));
    line("inputs", format!("{} ({})", num("inputs"), list(&f["input_alphabet"], 8)));
    match model {
        AnyModel::Dfa(_) => line("accepting", num("accepting")),
        _ => line("outputs", format!("{} ({})", num("outputs"), list(&f["output_alphabet"], 8))),
    }
    line("transitions", num("transitions"));
    if let AnyModel::Pmm(_) = model {
        line("distributions", num("distributions"));
        line("propositions", num("propositions"));
        line("learned", yes_no(&f["learned"]).to_string());
    }
    line("initial", f["initial"].as_str().unwrap_or_default().to_string());
    line("deterministic", yes_no(&f["deterministic"]).to_string());
    line("complete", yes_no(&f["complete"]).to_string());
    let minimal = match f["minimal"].as_bool() {
        Some(true) => "yes".to_string(),
        Some(false) => format!("no (the minimal machine has {} states)", num("minimal_states")),
        None => yes_no(&Value::Null).to_string(),
    };
    line("minimal", minimal);
    out
}

/// Runs `enap info`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let model = args.input.load()?;
    let path = args.input.model.display().to_string();
    if args.json {
        let mut obj = Map::new();
        obj.insert("model".into(), json!(path));
        obj.extend(describe(&model));
        outln!("{}", serde_json::to_string_pretty(&Value::Object(obj)).expect("JSON values serialise"));
    } else {
        out!("{}", render_text(&model, &path));
    }
    Ok(ExitCode::SUCCESS)
}
