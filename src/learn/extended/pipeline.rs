//! The whole `enap learn pmm` pipeline as a library type: hold episodes out, symbolize
//! features, choose the encoder, learn, and check the learned PMM on the held-out episodes.
//!
//! Use [`PmmPipeline`] when you start from a dataset as recorded (perhaps with continuous
//! `features` instead of input symbols) and want what the command line does; use
//! [`super::learn_pmm`] when the dataset already has symbols and you learn from all of it.
//!
//! The pipeline runs in two steps so that a caller can report between them (the command
//! line prints the symbolizer's summary and saves it before learning starts):
//! [`PmmPipeline::prepare`] splits and symbolizes, [`Prepared::learn`] learns, and
//! [`Prepared::held_out_check`] replays the held-out episodes.
//!
//! # Example
//! ```
//! use enap::learn::extended::{ExtendedConfig, PmmPipeline};
//! use enap::io::dataset::{Dataset, Episode, Step};
//! let step = |input: &str, a: f64| Step { input: Some(input.into()), action: vec![a], ..Step::default() };
//! let episode = |id: &str| Episode { id: id.into(), steps: vec![step("c0", 0.0), step("c1", 1.0)] };
//! let data = Dataset::from_episodes(vec![episode("a"), episode("b"), episode("c")], "demo.jsonl").unwrap();
//! let pipeline = PmmPipeline { holdout: Some(0.34), ..PmmPipeline::new(ExtendedConfig::default()) };
//! let mut prepared = pipeline.prepare(data).unwrap();
//! let learned = prepared.learn().unwrap();
//! let report = prepared.held_out_check(&learned).unwrap();
//! assert_eq!((report.episodes(), report.explained()), (1, 1));
//! ```

use std::fmt;

use super::{
    held_out_failures, learn_from_embeddings, learn_pmm, EncoderSpec, EqFailure, ExtendedConfig, ExtendedError,
};
use super::{HistoryEmbeddings, LearnedPmm};
use crate::data::{Dataset, SplitError};
#[cfg(feature = "robot")]
use crate::robot::{symbolize_dataset, Symbolization, SymbolizeError, SymbolizerConfig};

/// What [`PmmPipeline::prepare`] does before learning, and the learner's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PmmPipeline {
    /// Hold this fraction of the episodes out (drawn with `seed`) and learn from the rest.
    pub holdout: Option<f64>,
    /// Seed of the hold-out draw (the command line uses the encoder's seed here too).
    pub seed: u64,
    /// Symbolize the features even when the dataset has input symbols (a dataset with
    /// features and no symbols is always symbolized).
    pub symbolize: bool,
    /// HDBSCAN settings for the symbolizer.
    #[cfg(feature = "robot")]
    pub symbolizer: SymbolizerConfig,
    /// The history encoder; `None` picks `embeddings` when the dataset has them, else `window:1`.
    pub encoder: Option<EncoderSpec>,
    /// The extended L* settings (its `encoder` is replaced by the one chosen).
    pub config: ExtendedConfig,
}

impl PmmPipeline {
    /// A pipeline that learns from every episode with `config`, symbolizing only when the
    /// dataset has no symbols, and choosing the encoder from the data.
    pub fn new(config: ExtendedConfig) -> Self {
        Self {
            holdout: None,
            seed: config.seed,
            symbolize: false,
            #[cfg(feature = "robot")]
            symbolizer: SymbolizerConfig::default(),
            encoder: None,
            config,
        }
    }

    /// Splits off the held-out episodes, symbolizes (fitted on the training episodes only;
    /// held-out steps take the nearest cluster, as new steps online would) and picks the
    /// encoder. `data` is read by [`Dataset::read`] or built in memory.
    pub fn prepare(&self, data: Dataset) -> Result<Prepared, PipelineError> {
        let (train, held_out) = match self.holdout {
            Some(fraction) => {
                let (train, held) = data
                    .split_held_out(fraction, self.seed)
                    .map_err(|source| PipelineError::HoldOut { fraction, source })?;
                (train, Some(held))
            }
            None => (data, None),
        };
        #[cfg(feature = "robot")]
        let (train, held_out, symbolization) = if self.symbolize || train.symbols().is_none() {
            let file = train.source().display().to_string();
            let bad = |source| PipelineError::Symbolize { file: file.clone(), source };
            let (train, fit) = symbolize_dataset(train, &self.symbolizer).map_err(bad)?;
            let held_out = held_out.map(|h| fit.symbolizer.symbolize(h)).transpose().map_err(bad)?;
            (train, held_out, Some(fit))
        } else {
            (train, held_out, None)
        };
        #[cfg(not(feature = "robot"))]
        if train.symbols().is_none() || self.symbolize {
            return Err(PipelineError::NoSymbolizer { file: train.source().display().to_string() });
        }
        let encoder = self.encoder.unwrap_or(if train.embeddings().is_some() {
            EncoderSpec::Embeddings
        } else {
            EncoderSpec::Window(1)
        });
        let config = ExtendedConfig { encoder, ..self.config.clone() };
        Ok(Prepared {
            train,
            held_out,
            #[cfg(feature = "robot")]
            symbolization,
            config,
        })
    }
}

/// A dataset ready to learn from: the training episodes (with symbols), the held-out ones and
/// the settings with the encoder chosen.
#[derive(Debug)]
#[non_exhaustive]
pub struct Prepared {
    /// The episodes learned from.
    pub train: Dataset,
    /// The episodes held out, symbolized like the training ones.
    pub held_out: Option<Dataset>,
    /// The fitted symbolizer, when the features were symbolized.
    #[cfg(feature = "robot")]
    pub symbolization: Option<Symbolization>,
    /// The extended L* settings, with the encoder chosen.
    pub config: ExtendedConfig,
}

impl Prepared {
    /// Learns the PMM from the training episodes. The `embeddings` encoder takes the dataset's
    /// embedding column over instead of copying it (1M × 64 floats are 256 MB), so the
    /// training set has no embeddings afterwards.
    pub fn learn(&mut self) -> Result<LearnedPmm, ExtendedError> {
        if self.config.encoder == EncoderSpec::Embeddings && self.train.embeddings().is_some() {
            let cols = self.train.take_embeddings().expect("checked above");
            let t0 = std::time::Instant::now();
            let emb = HistoryEmbeddings::dense(cols.dim, cols.data);
            let encode_seconds = t0.elapsed().as_secs_f64();
            learn_from_embeddings(&self.train, emb, "embeddings", &self.config).map(|mut l| {
                l.stats.encode_seconds = encode_seconds;
                l
            })
        } else {
            learn_pmm(&self.train, &self.config)
        }
    }

    /// The held-out check: which held-out episodes `learned` cannot explain (the EQ's path
    /// search on episodes it never saw); `None` without a hold-out.
    pub fn held_out_check(&self, learned: &LearnedPmm) -> Option<HeldOutReport> {
        let held = self.held_out.as_ref()?;
        Some(HeldOutReport {
            ids: held.episode_ids().to_vec(),
            total: held.num_episodes() + self.train.num_episodes(),
            failures: held_out_failures(&self.train, held, &learned.hypothesis, &self.config),
        })
    }
}

/// What the held-out check found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HeldOutReport {
    /// The held-out episodes' ids, in their order.
    pub ids: Vec<String>,
    /// Episodes in the dataset before the split.
    pub total: usize,
    /// The held-out episodes the PMM cannot explain (indices into `ids`), shortest failing
    /// prefix first.
    pub failures: Vec<EqFailure>,
}

impl HeldOutReport {
    /// Held-out episodes.
    pub fn episodes(&self) -> usize {
        self.ids.len()
    }

    /// Held-out episodes the PMM explains.
    pub fn explained(&self) -> usize {
        self.ids.len() - self.failures.len()
    }
}

/// Why [`PmmPipeline::prepare`] failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum PipelineError {
    /// The hold-out fraction cannot be drawn (out of range, or leaves no episode).
    HoldOut {
        /// The fraction asked for.
        fraction: f64,
        /// What is wrong with it.
        source: SplitError,
    },
    /// The features could not be symbolized.
    #[cfg(feature = "robot")]
    Symbolize {
        /// The dataset file.
        file: String,
        /// What went wrong.
        source: SymbolizeError,
    },
    /// The dataset needs symbolizing, and the library was built without the `robot` feature.
    #[cfg(not(feature = "robot"))]
    NoSymbolizer {
        /// The dataset file.
        file: String,
    },
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PipelineError::HoldOut { fraction, source } => write!(f, "hold-out fraction {fraction}: {source}"),
            #[cfg(feature = "robot")]
            PipelineError::Symbolize { file, source } => write!(f, "{file}: {source}"),
            #[cfg(not(feature = "robot"))]
            PipelineError::NoSymbolizer { file } => write!(
                f,
                "{file}: the features must be symbolized, and this build of enap has no symbolizer (cargo feature `robot`)"
            ),
        }
    }
}

impl std::error::Error for PipelineError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            #[cfg(feature = "robot")]
            PipelineError::Symbolize { source, .. } => Some(source),
            _ => None,
        }
    }
}
