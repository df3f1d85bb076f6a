//! `enap symbolize`, and the symbolizer options `enap learn pmm` shares with it.

use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::cli::progress;
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::robot::{symbolize_dataset, NoisePolicy, Symbolization, SymbolizerConfig};

/// The HDBSCAN options (defaults: the ENAP setting).
#[derive(Debug, Clone, clap::Args)]
pub struct SymbolizerArgs {
    /// HDBSCAN's smallest cluster, in steps. Default: max(10, round(0.035 × steps)).
    #[arg(long, value_name = "N")]
    pub min_cluster_size: Option<usize>,
    /// HDBSCAN's min_samples. Default: max(2, round(0.25 × min-cluster-size)).
    #[arg(long, value_name = "N")]
    pub min_samples: Option<usize>,
    /// HDBSCAN's cluster selection epsilon, in the z-scored, projected feature space.
    #[arg(long, default_value_t = 0.05, value_name = "F")]
    pub cluster_epsilon: f64,
    /// Principal components the z-scored features are projected onto before clustering.
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub pca_dims: usize,
    /// Steps HDBSCAN leaves unclustered get their `own` symbol, `noise`, or the `nearest`
    /// cluster's.
    #[arg(long, value_enum, default_value_t = NoisePolicy::OwnSymbol, hide_possible_values = true, value_name = "own|nearest")]
    pub noise: NoisePolicy,
    /// Fit on this many steps drawn with --sample-seed, and give every other step the symbol of
    /// its nearest sampled step (noise if that one is noise): for datasets of a million steps.
    /// The default min-cluster-size and min-samples follow the sample's size.
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// The seed of --sample and of --kmeans.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub sample_seed: u64,
    /// Re-cluster with K-means at the number of clusters HDBSCAN found (the paper's clean-up of
    /// noise artefacts): every step gets a cluster, there is no noise symbol.
    #[arg(long)]
    pub kmeans: bool,
    /// Save the fitted symbolizer (normalisation, principal axes, centroids) as JSON, for
    /// `enap run pmm --symbolizer` to symbolize new steps the same way.
    #[arg(long, value_name = "FILE")]
    pub save_symbolizer: Option<PathBuf>,
}

impl SymbolizerArgs {
    /// The library configuration these options describe.
    pub fn config(&self) -> SymbolizerConfig {
        SymbolizerConfig {
            min_cluster_size: self.min_cluster_size,
            min_samples: self.min_samples,
            epsilon: self.cluster_epsilon,
            pca_dims: self.pca_dims,
            noise: self.noise,
            sample: self.sample,
            sample_seed: self.sample_seed,
            kmeans: self.kmeans,
        }
    }

    /// Writes the fitted symbolizer where `--save-symbolizer` says, if it says.
    pub fn save(&self, fit: &Symbolization) -> Result<(), CliError> {
        match &self.save_symbolizer {
            Some(p) => crate::cli::write_report(p, fit.symbolizer.to_json_string(), "symbolizer"),
            None => Ok(()),
        }
    }
}

/// One line for standard error: what the symbolizer found.
pub fn summary_line(fit: &Symbolization) -> String {
    let (steps, feature_dim, clusters) = (fit.symbols.len(), fit.symbolizer.feature_dim(), fit.symbolizer.clusters());
    let sampled = if fit.fitted_steps < steps {
        format!(", fitted on a sample of {} steps", fit.fitted_steps)
    } else {
        String::new()
    };
    format!(
        "symbolized {steps} steps of {feature_dim}-d features: {} clusters, {} noise steps{} \
         (min_cluster_size {}, min_samples {}, {} principal components{sampled})",
        clusters,
        fit.noise_steps,
        if fit.noise_steps > 0 && fit.symbolizer.inputs().len() == clusters {
            " (joined the nearest cluster)"
        } else {
            ""
        },
        fit.min_cluster_size,
        fit.min_samples,
        fit.symbolizer.pca_dims()
    )
}

/// The `symbolizer` object of `--stats` / `--json`.
pub fn summary_json(fit: &Symbolization, config: &SymbolizerConfig) -> serde_json::Value {
    let mut sizes = vec![0usize; fit.symbolizer.inputs().len()];
    for s in &fit.symbols {
        sizes[s.index()] += 1;
    }
    json!({
        "algorithm": "hdbscan",
        "clusters": fit.symbolizer.clusters(),
        "noise_steps": fit.noise_steps,
        "noise": match config.noise { NoisePolicy::OwnSymbol => "own", NoisePolicy::NearestCluster => "nearest" },
        "min_cluster_size": fit.min_cluster_size,
        "min_samples": fit.min_samples,
        "epsilon": config.epsilon,
        "pca_dims": fit.symbolizer.pca_dims(),
        "fitted_steps": fit.fitted_steps,
        "symbols": fit.symbolizer.inputs().symbols(),
        "steps_per_symbol": sizes,
    })
}

/// Arguments of `enap symbolize`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Clusters the steps' `features` with HDBSCAN (after z-scoring every dimension and projecting onto
the leading principal components) and writes the dataset with an `input` symbol on every step:
c0, c1, ... in order of first appearance, and `noise` for steps HDBSCAN leaves unclustered (or,
with --noise nearest, the nearest cluster's symbol). Features, actions and embeddings are kept.
`enap learn pmm` does the same by itself on a dataset that has features and no inputs.

Exit status: 0 written, 2 bad input (no features, no cluster found, bad options).

Examples:
  enap symbolize --data examples/data/pick-place-features.jsonl --out symbols.jsonl
  enap symbolize --data demos.npz --min-cluster-size 30 --noise nearest --out demos.jsonl --json")]
pub struct Args {
    /// Trajectory dataset with a `features` column (.jsonl or .npz).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Write the symbolized dataset here (JSON Lines); without it, to standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object on standard output (needs --out).
    #[arg(long)]
    pub json: bool,
    /// HDBSCAN options.
    #[command(flatten)]
    pub symbolizer: SymbolizerArgs,
}

/// Runs `enap symbolize`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.json && args.out.is_none() {
        return Err(CliError::bad_input(
            "--json prints the summary on standard output: give the dataset an --out FILE",
        ));
    }
    crate::cli::refuse_clobber(
        &[("--data", &args.data)],
        &[("--out", args.out.as_deref()), ("--save-symbolizer", args.symbolizer.save_symbolizer.as_deref())],
    )?;
    let quiet = args.json;
    let data = progress::spin(format!("reading {}", args.data.display()), quiet, || Dataset::read(&args.data))
        .map_err(CliError::bad_input)?;
    let config = args.symbolizer.config();
    let message = format!("HDBSCAN on {} steps", data.num_steps());
    let (data, fit) = progress::spin(message, quiet, || symbolize_dataset(data, &config))
        .map_err(|e| CliError::bad_input(format!("{}: {e}", args.data.display())))?;
    args.symbolizer.save(&fit)?;
    match &args.out {
        Some(p) => data.write_jsonl(p).map_err(CliError::failure)?,
        None => out!("{}", data.to_jsonl_string()),
    }
    if args.json {
        outln!("{}", summary_json(&fit, &config));
    } else {
        eprintln!("{}", summary_line(&fit));
    }
    Ok(ExitCode::SUCCESS)
}
