//! The observation table of L*: rows (prefixes), columns (suffixes) and their cells.

use std::collections::HashMap;

use crate::learn::fxhash::FxHashMap;

use crate::automata::{Symbol, SymbolIdx};
use crate::learn::traits::{MembershipOracle, OracleError};

pub(crate) const NO_ROW: u32 = u32::MAX;

/// One row: a prefix and its cells.
#[derive(Clone, Debug)]
pub(crate) struct Row<O> {
    pub(crate) word: Vec<SymbolIdx>,
    /// `cells[j]`: the last output of `word · suffixes[j]` (the initial output for ε · ε).
    pub(crate) cells: Vec<O>,
    /// Mealy tables: the output of the last symbol of `word` (the transition into the row).
    pub(crate) last: Option<O>,
    /// The upper row this row extends by one symbol (`NO_ROW` for ε and rows added whole).
    pub(crate) parent: u32,
    /// Whether the row is in the upper part (a short prefix, in S).
    pub(crate) upper: bool,
    /// The round in which the row entered S (0: the initial row ε).
    pub(crate) promoted_in: u32,
    /// For upper rows: the row of `word · a`, per input.
    pub(crate) succ: Vec<u32>,
    /// The row's content class: rows with equal cells have equal classes (see
    /// [`ObservationTable::refold`]).
    pub(crate) class: u32,
    /// How many cells `class` accounts for.
    folded: usize,
}

/// An observation table over input indices with outputs `O`.
///
/// Cells hold the *last* output of `prefix · suffix`; with enap's output convention this is
/// the state output for DFA/Moore tables (whose first column is ε) and the output of the
/// suffix's last symbol for Mealy tables (which keep the transition output in
/// the row's `last` field instead of an ε column).
#[derive(Clone, Debug)]
pub struct ObservationTable<O> {
    k: usize,
    mealy: bool,
    pub(crate) rows: Vec<Row<O>>,
    index: FxHashMap<Vec<SymbolIdx>, u32>,
    pub(crate) upper: Vec<u32>,
    pub(crate) suffixes: Vec<Vec<SymbolIdx>>,
    pub(crate) round: u32,
    /// Per column j: (class over columns `..j`, cell j) -> class over columns `..=j`. Classes
    /// are refined one column at a time, so a row's class costs one small lookup per column.
    levels: Vec<FxHashMap<(u32, O), u32>>,
    /// The words of the last [`ObservationTable::fill`], kept so that the next fill writes
    /// into memory already in use instead of fresh pages (first-touch faults were a visible
    /// share of a learning run in a fresh process).
    flat: Vec<SymbolIdx>,
}

impl<O: Symbol> ObservationTable<O> {
    /// A table with the single row ε and the given columns.
    pub(crate) fn new(k: usize, mealy: bool, suffixes: Vec<Vec<SymbolIdx>>) -> Self {
        let mut t = Self {
            k,
            mealy,
            rows: Vec::new(),
            index: FxHashMap::default(),
            upper: Vec::new(),
            suffixes: Vec::new(),
            round: 1,
            levels: Vec::new(),
            flat: Vec::new(),
        };
        for s in suffixes {
            t.add_suffix(s);
        }
        let eps = t.add_row(Vec::new(), NO_ROW);
        t.promote(eps);
        t.rows[eps as usize].promoted_in = 0;
        t
    }

    /// The suffixes (columns), in order.
    pub fn suffixes(&self) -> &[Vec<SymbolIdx>] {
        &self.suffixes
    }

    /// The upper prefixes (S), in the order they were added.
    pub fn upper_prefixes(&self) -> impl Iterator<Item = &[SymbolIdx]> {
        self.upper.iter().map(|&r| self.rows[r as usize].word.as_slice())
    }

    /// Number of rows (upper and lower).
    pub fn num_rows(&self) -> usize {
        self.rows.len()
    }

    /// The row of `word`, if the table has one.
    pub(crate) fn row_of(&self, word: &[SymbolIdx]) -> Option<u32> {
        self.index.get(word).copied()
    }

    pub(crate) fn add_row(&mut self, word: Vec<SymbolIdx>, parent: u32) -> u32 {
        if let Some(r) = self.row_of(&word) {
            return r;
        }
        let r = self.rows.len() as u32;
        self.index.insert(word.clone(), r);
        self.rows.push(Row {
            word,
            cells: Vec::new(),
            last: None,
            parent,
            upper: false,
            promoted_in: 0,
            succ: Vec::new(),
            class: 0,
            folded: 0,
        });
        r
    }

    /// Number of distinct row contents so far (class ids are `0..num_classes()`).
    pub(crate) fn num_classes(&self) -> usize {
        self.levels.last().map_or(1, |l| l.len().max(1))
    }

    /// Brings every row's class up to date with its cells.
    fn refold(&mut self) {
        let levels = &mut self.levels;
        for row in &mut self.rows {
            while row.folded < row.cells.len() {
                let j = row.folded;
                let level = &mut levels[j];
                let next = level.len() as u32;
                row.class = *level.entry((row.class, row.cells[j].clone())).or_insert(next);
                row.folded += 1;
            }
        }
    }

    /// Moves a row to S and adds its one-symbol extensions.
    pub(crate) fn promote(&mut self, r: u32) {
        if self.rows[r as usize].upper {
            return;
        }
        self.rows[r as usize].upper = true;
        self.rows[r as usize].promoted_in = self.round;
        self.upper.push(r);
        let mut succ = Vec::with_capacity(self.k);
        for i in 0..self.k as u32 {
            let mut w = self.rows[r as usize].word.clone();
            w.push(SymbolIdx(i));
            succ.push(self.add_row(w, r));
        }
        self.rows[r as usize].succ = succ;
    }

    /// Adds a column unless present; returns whether it was new.
    pub(crate) fn add_suffix(&mut self, suffix: Vec<SymbolIdx>) -> bool {
        if self.suffixes.contains(&suffix) {
            return false;
        }
        self.suffixes.push(suffix);
        self.levels.push(FxHashMap::default());
        true
    }

    /// Asks every missing cell (and, for Mealy tables, every missing transition output) in one
    /// batch.
    pub(crate) fn fill(&mut self, oracle: &mut dyn MembershipOracle<Output = O>) -> Result<(), OracleError> {
        // (row, column or usize::MAX for the row's own last output, end of the word in `flat`)
        let mut jobs: Vec<(u32, usize, usize)> = Vec::new();
        let mut flat = std::mem::take(&mut self.flat);
        flat.clear();
        let new_cells: usize = self.rows.iter().map(|r| self.suffixes.len() - r.cells.len() + 1).sum();
        jobs.reserve(new_cells);
        flat.reserve(new_cells * (self.rows.last().map_or(0, |r| r.word.len()) + 4));
        for (r, row) in self.rows.iter().enumerate() {
            if self.mealy && row.last.is_none() && !row.word.is_empty() {
                flat.extend_from_slice(&row.word);
                jobs.push((r as u32, usize::MAX, flat.len()));
            }
            for (j, e) in self.suffixes.iter().enumerate().skip(row.cells.len()) {
                flat.extend_from_slice(&row.word);
                flat.extend_from_slice(e);
                jobs.push((r as u32, j, flat.len()));
            }
        }
        if jobs.is_empty() {
            self.flat = flat;
            self.refold();
            return Ok(());
        }
        let mut start = 0;
        let mut asked: Vec<&[SymbolIdx]> = Vec::with_capacity(jobs.len());
        for &(_, _, end) in &jobs {
            if end > start {
                asked.push(&flat[start..end]);
            }
            start = end;
        }
        let answers = oracle.answer_last(&asked);
        drop(asked);
        self.flat = flat;
        let mut answers = answers?.into_iter();
        let mut start = 0;
        for (r, j, end) in jobs {
            let cell = if end == start {
                oracle.initial_output()?.ok_or(OracleError::NoInitialOutput)?
            } else {
                answers.next().ok_or(OracleError::TooFewAnswers)?
            };
            start = end;
            let row = &mut self.rows[r as usize];
            if j == usize::MAX {
                row.last = Some(cell);
            } else {
                debug_assert_eq!(row.cells.len(), j);
                row.cells.push(cell);
            }
        }
        self.refold();
        Ok(())
    }

    /// Lower rows whose cells match no upper row: one per distinct content, or only the
    /// first when `first_only`. Call after [`ObservationTable::fill`].
    pub(crate) fn unclosed(&self, first_only: bool) -> Vec<u32> {
        let nc = self.num_classes();
        let mut covered = vec![false; nc];
        for &r in &self.upper {
            covered[self.rows[r as usize].class as usize] = true;
        }
        let mut out = Vec::new();
        for (r, row) in self.rows.iter().enumerate() {
            let c = row.class as usize;
            if !row.upper && !covered[c] {
                covered[c] = true;
                out.push(r as u32);
                if first_only {
                    break;
                }
            }
        }
        out
    }

    /// A suffix that separates two equal upper rows after one more symbol, if any.
    pub(crate) fn inconsistency(&self) -> Option<Vec<SymbolIdx>> {
        let mut first_of = vec![NO_ROW; self.num_classes()];
        for &u in &self.upper {
            let c = self.rows[u as usize].class as usize;
            if first_of[c] == NO_ROW {
                first_of[c] = u;
                continue;
            }
            let (a, b) = (&self.rows[first_of[c] as usize], &self.rows[u as usize]);
            for i in 0..self.k {
                let (ra, rb) = (&self.rows[a.succ[i] as usize], &self.rows[b.succ[i] as usize]);
                if self.mealy && ra.last != rb.last {
                    return Some(vec![SymbolIdx(i as u32)]);
                }
                if ra.class != rb.class {
                    let j = (0..self.suffixes.len()).find(|&j| ra.cells[j] != rb.cells[j]).expect("classes differ");
                    let mut s = vec![SymbolIdx(i as u32)];
                    s.extend_from_slice(&self.suffixes[j]);
                    return Some(s);
                }
            }
        }
        None
    }

    /// The table as the paper prints it: a title, the suffixes as columns, the upper rows,
    /// a rule, then the lower rows; lower rows that extend a row added this round are written
    /// `u · a`.
    pub(crate) fn render(&self, title: &str, input_names: &[String], output_text: &dyn Fn(&O) -> String) -> String {
        let short = input_names.iter().all(|n| n.chars().count() == 1);
        let word = |w: &[SymbolIdx]| -> String {
            if w.is_empty() {
                return "ε".to_string();
            }
            let parts: Vec<&str> = w.iter().map(|i| input_names[i.index()].as_str()).collect();
            parts.join(if short { "" } else { " " })
        };
        let label = |row: &Row<O>| -> String {
            if row.parent != NO_ROW {
                let parent = &self.rows[row.parent as usize];
                if parent.promoted_in == self.round && parent.promoted_in != 0 && !row.upper {
                    let (head, tail) = row.word.split_at(row.word.len() - 1);
                    return format!("{} · {}", word(head), word(tail));
                }
            }
            word(&row.word)
        };
        let mut header = vec![title.to_string()];
        if self.mealy {
            header.push("out".to_string());
        }
        header.extend(self.suffixes.iter().map(|s| word(s)));
        let line = |row: &Row<O>| -> Vec<String> {
            let mut v = vec![label(row)];
            if self.mealy {
                v.push(row.last.as_ref().map_or_else(|| "-".to_string(), output_text));
            }
            v.extend(row.cells.iter().map(output_text));
            v
        };
        let upper: Vec<Vec<String>> = self.upper.iter().map(|&r| line(&self.rows[r as usize])).collect();
        let mut lower_rows: Vec<&Row<O>> = self.rows.iter().filter(|r| !r.upper).collect();
        // Lower rows in the order of the upper row they extend, then by input.
        let position: HashMap<u32, usize> = self.upper.iter().enumerate().map(|(p, &r)| (r, p)).collect();
        lower_rows.sort_by_key(|r| (position.get(&r.parent).copied().unwrap_or(usize::MAX), r.word.last().copied()));
        let lower: Vec<Vec<String>> = lower_rows.into_iter().map(line).collect();
        let widths: Vec<usize> = (0..header.len())
            .map(|c| {
                std::iter::once(&header).chain(&upper).chain(&lower).map(|r| r[c].chars().count()).max().unwrap_or(0)
            })
            .collect();
        let fmt_line = |cells: &[String]| -> String {
            let parts: Vec<String> =
                cells.iter().zip(&widths).map(|(c, &w)| format!("{c}{}", " ".repeat(w - c.chars().count()))).collect();
            let mut s = format!("{} | {}", parts[0], parts[1..].join(" "));
            s.truncate(s.trim_end().len());
            s
        };
        let rule = format!(
            "{}-+-{}",
            "-".repeat(widths[0]),
            "-".repeat(widths[1..].iter().sum::<usize>() + widths.len().saturating_sub(2))
        );
        let mut out = String::new();
        out.push_str(&fmt_line(&header));
        out.push('\n');
        out.push_str(&rule);
        out.push('\n');
        for l in &upper {
            out.push_str(&fmt_line(l));
            out.push('\n');
        }
        out.push_str(&rule);
        out.push('\n');
        for l in &lower {
            out.push_str(&fmt_line(l));
            out.push('\n');
        }
        out
    }
}
