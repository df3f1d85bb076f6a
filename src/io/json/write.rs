//! The JSON writer: the model's document serialised field by field, straight to the output (no
//! intermediate `Value` tree), so a million-state model costs no more than its text.

use std::fmt::Display;

use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Serialize, Serializer};

use super::FORMAT_VERSION;
use crate::automata::{AnyModel, DetMachine, MachineKind, Pmm, StateId, Symbol};

/// Serialises a list of displayable symbols as JSON strings.
struct Names<'a, S>(&'a [S]);

impl<S: Display> Serialize for Names<'_, S> {
    fn serialize<Z: Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
        s.collect_seq(self.0.iter().map(|x| x.to_string()))
    }
}

/// The optional field of a deterministic machine's state: its key and value (`accepting`, a
/// Moore state's `output`).
type StateField<'a> = &'a dyn Fn(StateId) -> Option<(&'static str, serde_json::Value)>;

/// Serialises the states of a deterministic machine (`id`, `label`, and the state field).
struct DetStates<'a, M> {
    m: &'a M,
    field: StateField<'a>,
}

impl<M: DetMachine> Serialize for DetStates<'_, M> {
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        let m = self.m;
        let mut seq = z.serialize_seq(Some(m.num_states()))?;
        for s in m.states() {
            seq.serialize_element(&DetState { name: m.state_name(s), id: s.0, field: (self.field)(s) })?;
        }
        seq.end()
    }
}

struct DetState<'a> {
    id: u32,
    name: &'a str,
    field: Option<(&'static str, serde_json::Value)>,
}

impl Serialize for DetState<'_> {
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        let mut o = z.serialize_map(Some(3))?;
        o.serialize_entry("id", &self.id)?;
        o.serialize_entry("label", self.name)?;
        if let Some((key, value)) = &self.field {
            o.serialize_entry(key, value)?;
        }
        o.end()
    }
}

/// Serialises the transitions of a deterministic machine (`from`, `input`, `output` for Mealy, `to`).
struct DetTransitions<'a, M>(&'a M);

impl<M> Serialize for DetTransitions<'_, M>
where
    M: DetMachine,
    M::Input: Display,
    M::Output: Display,
{
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        let m = self.0;
        let mut seq = z.serialize_seq(None)?;
        let inputs: Vec<String> = m.inputs().symbols().iter().map(|x| x.to_string()).collect();
        let outputs: Vec<String> = m.outputs().symbols().iter().map(|x| x.to_string()).collect();
        for s in m.states() {
            for (i, _) in m.inputs().iter() {
                let Some(t) = m.successor(s, i) else { continue };
                let output = m.transition_output(s, i).map(|o| outputs[o.index()].as_str());
                seq.serialize_element(&DetTransition { from: s.0, input: &inputs[i.index()], output, to: t.0 })?;
            }
        }
        seq.end()
    }
}

#[derive(Serialize)]
struct DetTransition<'a> {
    from: u32,
    input: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    output: Option<&'a str>,
    to: u32,
}

/// Serialises a PMM's states (`id`, `label`, `props`).
struct PmmStates<'a, I: Symbol, O: Symbol>(&'a Pmm<I, O>);

#[derive(Serialize)]
struct PmmStateOut<'a> {
    id: u32,
    label: &'a str,
    props: &'a [String],
}

impl<I: Symbol, O: Symbol> Serialize for PmmStates<'_, I, O> {
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        let m = self.0;
        let mut seq = z.serialize_seq(Some(m.num_states()))?;
        for s in m.state_ids() {
            let st = m.state(s);
            seq.serialize_element(&PmmStateOut { id: s.0, label: &st.label, props: &st.props })?;
        }
        seq.end()
    }
}

/// Serialises a PMM's transitions, with the statistics of learned edges.
struct PmmTransitions<'a, I: Symbol, O: Symbol>(&'a Pmm<I, O>);

#[derive(Serialize)]
struct PmmTransitionOut<'a> {
    from: u32,
    input: &'a str,
    output: Option<&'a str>,
    to: u32,
    prob: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    count: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    action_mean: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    action_var: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    nis: Option<Vec<&'a str>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    provenance: Option<Vec<[u32; 2]>>,
}

impl<I: Symbol + Display, O: Symbol + Display> Serialize for PmmTransitions<'_, I, O> {
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        let m = self.0;
        let inputs: Vec<String> = m.inputs().symbols().iter().map(|x| x.to_string()).collect();
        let outputs: Vec<String> = m.outputs().symbols().iter().map(|x| x.to_string()).collect();
        let mut seq = z.serialize_seq(Some(m.num_branches()))?;
        for s in m.state_ids() {
            for (i, _) in m.inputs().iter() {
                for b in m.distribution(s, i) {
                    let st = b.stats.as_deref();
                    seq.serialize_element(&PmmTransitionOut {
                        from: s.0,
                        input: &inputs[i.index()],
                        output: b.output.map(|o| outputs[o.index()].as_str()),
                        to: b.to.0,
                        prob: b.prob,
                        count: st.map(|st| st.count),
                        action_mean: st.map(|st| st.action_mean.as_slice()),
                        action_var: st.map(|st| st.action_var.as_slice()),
                        nis: st.map(|st| st.nis.iter().map(|x| inputs[x.index()].as_str()).collect()),
                        provenance: st.map(|st| st.provenance.iter().map(|p| [p.episode, p.step]).collect()),
                    })?;
                }
            }
        }
        seq.end()
    }
}

/// A model's whole document, in the format's field order.
pub(super) struct Document<'a>(pub(super) &'a AnyModel);

fn det_document<M, Z>(m: &M, format: &str, field: StateField<'_>, z: Z) -> Result<Z::Ok, Z::Error>
where
    M: DetMachine,
    M::Input: Display,
    M::Output: Display,
    Z: Serializer,
{
    let mut doc = z.serialize_map(None)?;
    doc.serialize_entry("format", format)?;
    doc.serialize_entry("version", &FORMAT_VERSION)?;
    doc.serialize_entry("initial", &m.initial().0)?;
    doc.serialize_entry("inputs", &Names(m.inputs().symbols()))?;
    if m.kind() != MachineKind::Dfa {
        doc.serialize_entry("outputs", &Names(m.outputs().symbols()))?;
    }
    doc.serialize_entry("states", &DetStates { m, field })?;
    doc.serialize_entry("transitions", &DetTransitions(m))?;
    doc.end()
}

impl Serialize for Document<'_> {
    fn serialize<Z: Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        use serde_json::Value;
        match self.0 {
            AnyModel::Dfa(m) => {
                det_document(m, "enap.dfa", &|s| Some(("accepting", Value::Bool(m.is_accepting(s)))), z)
            }
            AnyModel::Mealy(m) => det_document(m, "enap.mealy", &|_| None, z),
            AnyModel::Moore(m) => det_document(
                m,
                "enap.moore",
                &|s| Some(("output", Value::String(m.outputs().symbol(m.output_of(s)).to_string()))),
                z,
            ),
            AnyModel::Pmm(m) => {
                let mut doc = z.serialize_map(None)?;
                doc.serialize_entry("format", "enap.pmm")?;
                doc.serialize_entry("version", &FORMAT_VERSION)?;
                doc.serialize_entry("initial", &m.initial().0)?;
                doc.serialize_entry("inputs", &Names(m.inputs().symbols()))?;
                doc.serialize_entry("outputs", &Names(m.outputs().symbols()))?;
                doc.serialize_entry("states", &PmmStates(m))?;
                doc.serialize_entry("transitions", &PmmTransitions(m))?;
                if !m.episode_ids().is_empty() {
                    doc.serialize_entry("episodes", m.episode_ids())?;
                }
                doc.end()
            }
        }
    }
}
