//! Words: finite sequences of symbols.

use std::fmt;
use std::ops::{Deref, DerefMut};

/// A finite sequence of symbols (inputs or outputs).
///
/// A thin wrapper over `Vec<S>` that prints as `a·b·c` (`ε` when empty) and dereferences to a
/// slice, so all slice methods are available.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Word<S>(pub Vec<S>);

impl<S> Word<S> {
    /// The empty word ε.
    pub fn empty() -> Self {
        Word(Vec::new())
    }

    /// The word followed by `other`.
    pub fn concat(&self, other: &[S]) -> Self
    where
        S: Clone,
    {
        let mut v = self.0.clone();
        v.extend_from_slice(other);
        Word(v)
    }

    /// The underlying vector.
    pub fn into_vec(self) -> Vec<S> {
        self.0
    }
}

impl<S> Deref for Word<S> {
    type Target = Vec<S>;
    fn deref(&self) -> &Vec<S> {
        &self.0
    }
}

impl<S> DerefMut for Word<S> {
    fn deref_mut(&mut self) -> &mut Vec<S> {
        &mut self.0
    }
}

impl<S> From<Vec<S>> for Word<S> {
    fn from(v: Vec<S>) -> Self {
        Word(v)
    }
}

impl<S: Clone> From<&[S]> for Word<S> {
    fn from(v: &[S]) -> Self {
        Word(v.to_vec())
    }
}

impl<S> FromIterator<S> for Word<S> {
    fn from_iter<T: IntoIterator<Item = S>>(iter: T) -> Self {
        Word(iter.into_iter().collect())
    }
}

impl<S> IntoIterator for Word<S> {
    type Item = S;
    type IntoIter = std::vec::IntoIter<S>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl<S: fmt::Display> fmt::Display for Word<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("ε");
        }
        for (i, s) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("·")?;
            }
            write!(f, "{s}")?;
        }
        Ok(())
    }
}
