//! enap learns automata and proves things about them.
#![warn(missing_docs)]

pub mod automata;
pub mod check;
pub mod cli;
pub mod io;
pub mod learn;
pub mod robot;
pub mod special;
