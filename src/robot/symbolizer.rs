//! Features → symbols: the ENAP symbol abstraction, HDBSCAN over the steps' feature vectors.
//!
//! Use it when a dataset carries continuous `features` (an encoder's output, sensor readings)
//! instead of `input` symbols: the extended L* needs a finite input alphabet, and this module
//! discovers one without being told how many symbols there are. `enap learn pmm` calls it on
//! such datasets; `enap symbolize` writes the symbolized dataset for inspection.
//!
//! The pipeline (defaults from the ENAP authors' code, see the book's *Design and architecture* chapter):
//! 1. z-score every feature dimension (a constant dimension becomes 0);
//! 2. project onto the first [`SymbolizerConfig::pca_dims`] principal components;
//! 3. HDBSCAN with `min_cluster_size = max(10, round(0.035 N))`,
//!    `min_samples = max(2, round(0.25 min_cluster_size))` and cluster selection ε = 0.05;
//! 4. clusters become the symbols `c0, c1, …`, numbered by first appearance in the dataset's row
//!    order; HDBSCAN's noise steps get the symbol `noise` ([`NoisePolicy::OwnSymbol`]) or the
//!    nearest cluster's ([`NoisePolicy::NearestCluster`], what the paper does for StackLego).
//!
//! The fitted [`Symbolizer`] keeps the normalisation, the projection and the cluster centroids,
//! so steps it never saw (held-out episodes, a robot running online) get the symbol of the
//! nearest centroid with [`Symbolizer::assign`].

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;

use crate::automata::{Alphabet, SymbolIdx};
use crate::data::{Columns, Dataset};

/// The symbol HDBSCAN's noise steps get under [`NoisePolicy::OwnSymbol`].
pub const NOISE_SYMBOL: &str = "noise";

/// What becomes of the steps HDBSCAN leaves unclustered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NoisePolicy {
    /// They share one extra symbol, [`NOISE_SYMBOL`] (the authors' code).
    #[default]
    OwnSymbol,
    /// Each takes the symbol of the nearest cluster centroid.
    NearestCluster,
}

named_choices!("noise policy", NoisePolicy { OwnSymbol => "own", NearestCluster => "nearest" });

/// How to symbolize; [`Default`] is the ENAP setting.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SymbolizerConfig {
    /// Smallest cluster HDBSCAN reports; `None`: `max(10, round(0.035 N))` for N steps.
    pub min_cluster_size: Option<usize>,
    /// Neighbours behind a core distance; `None`: `max(2, round(0.25 min_cluster_size))`.
    pub min_samples: Option<usize>,
    /// HDBSCAN's cluster selection ε, in the projected, z-scored space.
    pub epsilon: f64,
    /// Principal components kept (all of them when the features have fewer dimensions).
    pub pca_dims: usize,
    /// What noise steps become.
    pub noise: NoisePolicy,
    /// Fit HDBSCAN (and the normalisation and projection) on this many steps drawn with
    /// [`SymbolizerConfig::sample_seed`] instead of all of them, and give every other step the
    /// symbol of its nearest sampled step (noise if that one is noise): for datasets too big to
    /// cluster whole. `None`, or a number not below the dataset's steps: every step is fitted.
    /// The default `min_cluster_size` and `min_samples` follow the sample's size.
    pub sample: Option<usize>,
    /// The seed of the sample (and of K-means++'s first centres under [`SymbolizerConfig::kmeans`]).
    pub sample_seed: u64,
    /// Re-cluster with K-means (k-means++ start, Lloyd's iterations) using the number of
    /// clusters HDBSCAN found, as the paper does to remove noise artefacts: every step gets a
    /// cluster, so there is no noise symbol. Off by default.
    pub kmeans: bool,
}

impl Default for SymbolizerConfig {
    fn default() -> Self {
        SymbolizerConfig {
            min_cluster_size: None,
            min_samples: None,
            epsilon: 0.05,
            pca_dims: 10,
            noise: NoisePolicy::OwnSymbol,
            sample: None,
            sample_seed: 0,
            kmeans: false,
        }
    }
}

/// Why symbolizing failed.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SymbolizeError {
    /// The dataset has no `features` column.
    #[error("the dataset has no `features` to symbolize")]
    NoFeatures,
    /// A parameter is out of range.
    #[error("symbolizer: {0}")]
    BadConfig(String),
    /// HDBSCAN put every step into noise.
    #[error(
        "HDBSCAN found no cluster among {steps} steps (min_cluster_size {min_cluster_size}, min_samples {min_samples}): \
         too few steps, or features without dense groups; try a smaller --min-cluster-size"
    )]
    NoClusters {
        /// Steps clustered.
        steps: usize,
        /// The `min_cluster_size` used.
        min_cluster_size: usize,
        /// The `min_samples` used.
        min_samples: usize,
    },
    /// A feature vector to assign has the wrong length or a non-finite value.
    #[error("feature vector: {0}")]
    BadFeatures(String),
    /// A saved symbolizer that cannot be read back.
    #[error("not a valid enap.symbolizer file: {0}")]
    BadFile(String),
}

/// The saved form of a [`Symbolizer`] (`"format": "enap.symbolizer"`).
#[derive(serde::Serialize, serde::Deserialize)]
struct SymbolizerFile {
    format: String,
    version: u32,
    /// The symbols, by index: clusters first, then `noise` if the fit had it.
    inputs: Vec<String>,
    mean: Vec<f64>,
    inv_std: Vec<f64>,
    components: Vec<Vec<f64>>,
    centroids: Vec<Vec<f64>>,
}

/// A fitted symbolizer: normalisation, projection and one centroid per cluster.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbolizer {
    mean: Vec<f64>,
    /// 1 / standard deviation, 0 for a constant dimension.
    inv_std: Vec<f64>,
    /// Principal axes, one row of `mean.len()` values each.
    components: Vec<Vec<f64>>,
    /// Cluster centroids in the projected space, by cluster number.
    centroids: Vec<Vec<f64>>,
    inputs: Alphabet<String>,
}

/// The result of [`SymbolizerConfig::fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct Symbolization {
    /// The fitted symbolizer (for steps not in the fitted data).
    pub symbolizer: Symbolizer,
    /// The symbol of every fitted step, indexing [`Symbolizer::inputs`].
    pub symbols: Vec<SymbolIdx>,
    /// Steps HDBSCAN left as noise (before the [`NoisePolicy`] is applied).
    pub noise_steps: usize,
    /// The `min_cluster_size` used.
    pub min_cluster_size: usize,
    /// The `min_samples` used.
    pub min_samples: usize,
    /// Steps HDBSCAN clustered: all of them, or the [`SymbolizerConfig::sample`].
    pub fitted_steps: usize,
}

impl SymbolizerConfig {
    /// The `min_cluster_size` and `min_samples` used for `steps` steps.
    pub fn sizes(&self, steps: usize) -> (usize, usize) {
        let mcs = self.min_cluster_size.unwrap_or_else(|| 10.max((0.035 * steps as f64).round() as usize));
        let ms = self.min_samples.unwrap_or_else(|| 2.max((0.25 * mcs as f64).round() as usize));
        (mcs, ms)
    }

    /// Fits the symbolizer on `features` (one row per step) and symbolizes those steps.
    ///
    /// # Errors
    /// [`SymbolizeError::BadConfig`] for a `min_cluster_size` below 2, a `min_samples` of 0, a
    /// negative or non-finite ε or 0 principal components; [`SymbolizeError::NoClusters`] when
    /// every step is noise; [`SymbolizeError::BadFeatures`] for no rows or non-finite values.
    pub fn fit(&self, features: &Columns<f64>) -> Result<Symbolization, SymbolizeError> {
        let n = features.data.len().checked_div(features.dim).unwrap_or(0);
        if n == 0 {
            return Err(SymbolizeError::BadFeatures("no steps to symbolize".into()));
        }
        if let Some(p) = features.data.iter().position(|x| !x.is_finite()) {
            return Err(SymbolizeError::BadFeatures(format!(
                "row {}, value {} is not finite",
                p / features.dim,
                p % features.dim
            )));
        }
        // The fitted rows, in row order: all, or a seeded sample.
        let rows: Vec<usize> = match self.sample {
            Some(m) if m < n => {
                if m == 0 {
                    return Err(SymbolizeError::BadConfig("a sample needs at least one step".into()));
                }
                sample_rows(n, m, self.sample_seed)
            }
            _ => (0..n).collect(),
        };
        let fitted = rows.len();
        let (mcs, ms) = self.sizes(fitted);
        if mcs < 2 {
            return Err(SymbolizeError::BadConfig(format!("min_cluster_size must be at least 2, got {mcs}")));
        }
        if ms == 0 {
            return Err(SymbolizeError::BadConfig("min_samples must be at least 1".into()));
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return Err(SymbolizeError::BadConfig(format!("epsilon must be finite and ≥ 0, got {}", self.epsilon)));
        }
        if self.pca_dims == 0 {
            return Err(SymbolizeError::BadConfig("at least one principal component is needed".into()));
        }
        // Too few steps for one cluster is the same answer as no cluster.
        if fitted < mcs || fitted <= ms {
            return Err(SymbolizeError::NoClusters { steps: fitted, min_cluster_size: mcs, min_samples: ms });
        }
        let (mean, inv_std) = moments(features, &rows);
        // Huge values (±1e308) overflow the z-score; PCA and the clustering would see infinities.
        let z_ok =
            |r: usize| features.row(r).iter().zip(&mean).zip(&inv_std).all(|((x, m), s)| ((x - m) * s).is_finite());
        let bad_row =
            if mean.iter().chain(&inv_std).all(|x| x.is_finite()) { (0..n).find(|&r| !z_ok(r)) } else { Some(0) };
        if let Some(row) = bad_row {
            return Err(SymbolizeError::BadFeatures(format!(
                "the features are too large to standardise (row {row} overflows to infinity; keep values within \
                 about ±1e150)"
            )));
        }
        let components = principal_axes(features, &rows, &mean, &inv_std, self.pca_dims);
        let mut partial = Symbolizer { mean, inv_std, components, centroids: Vec::new(), inputs: Alphabet::default() };
        let k = partial.components.len();
        // Every step projected, row-major `n × k`.
        let mut points = vec![0.0; n * k];
        points.par_chunks_mut(k).enumerate().for_each(|(r, out)| partial.project_into(features.row(r), out));
        if let Some(p) = points.iter().position(|x| !x.is_finite()) {
            return Err(SymbolizeError::BadFeatures(format!(
                "the features are too large to standardise (row {} overflows to infinity; keep values within \
                 about ±1e150)",
                p / k
            )));
        }
        let point = |r: usize| &points[r * k..(r + 1) * k];

        let params = super::hdbscan::Params { min_cluster_size: mcs, min_samples: ms, epsilon: self.epsilon };
        let labels = if fitted == n {
            super::hdbscan::labels(&points, k, &params)
        } else {
            let fit_points: Vec<f64> = rows.iter().flat_map(|&r| point(r)).copied().collect();
            let fit_labels = super::hdbscan::labels(&fit_points, k, &params);
            // The other steps take their nearest sampled step's label.
            let mut labels = vec![0i32; n];
            let mut is_fitted = vec![false; n];
            for (&r, &l) in rows.iter().zip(&fit_labels) {
                labels[r] = l;
                is_fitted[r] = true;
            }
            let others: Vec<usize> = (0..n).filter(|&r| !is_fitted[r]).collect();
            let nearest = super::hdbscan::nearest(&fit_points, k, others.iter().map(|&r| point(r)));
            for (&r, &j) in others.iter().zip(&nearest) {
                labels[r] = fit_labels[j];
            }
            labels
        };

        let hdbscan_noise = labels.iter().filter(|&&l| l < 0).count();
        let labels = if self.kmeans {
            let clusters = labels.iter().filter(|&&l| l >= 0).collect::<std::collections::BTreeSet<_>>().len();
            if clusters == 0 {
                return Err(SymbolizeError::NoClusters { steps: fitted, min_cluster_size: mcs, min_samples: ms });
            }
            kmeans(&points, k, clusters, self.sample_seed)
        } else {
            labels
        };
        // Clusters numbered by first appearance, so the names do not depend on HDBSCAN's order.
        let mut renumber: std::collections::HashMap<i32, usize> = std::collections::HashMap::new();
        let cluster_of: Vec<Option<usize>> = labels
            .iter()
            .map(|&l| {
                (l >= 0).then(|| {
                    let next = renumber.len();
                    *renumber.entry(l).or_insert(next)
                })
            })
            .collect();
        let clusters = renumber.len();
        let noise_steps = hdbscan_noise;
        if clusters == 0 {
            return Err(SymbolizeError::NoClusters { steps: fitted, min_cluster_size: mcs, min_samples: ms });
        }
        let mut sums = vec![vec![0.0; k]; clusters];
        let mut counts = vec![0usize; clusters];
        for (r, c) in cluster_of.iter().enumerate() {
            if let Some(c) = *c {
                counts[c] += 1;
                sums[c].iter_mut().zip(point(r)).for_each(|(s, x)| *s += x);
            }
        }
        partial.centroids =
            sums.into_iter().zip(&counts).map(|(s, &c)| s.into_iter().map(|x| x / c as f64).collect()).collect();
        let mut names: Vec<String> = (0..clusters).map(|c| format!("c{c}")).collect();
        let own_noise = self.noise == NoisePolicy::OwnSymbol && cluster_of.iter().any(Option::is_none);
        if own_noise {
            names.push(NOISE_SYMBOL.to_string());
        }
        partial.inputs = Alphabet::new(names);
        let symbols = cluster_of
            .iter()
            .enumerate()
            .map(|(r, c)| match c {
                Some(c) => SymbolIdx(*c as u32),
                None if own_noise => SymbolIdx(clusters as u32),
                None => SymbolIdx(partial.nearest(point(r)) as u32),
            })
            .collect();
        Ok(Symbolization {
            symbolizer: partial,
            symbols,
            noise_steps,
            min_cluster_size: mcs,
            min_samples: ms,
            fitted_steps: fitted,
        })
    }
}

/// K-means on row-major `points` (`dim` values each) with `k` clusters: k-means++ seeding
/// drawn with `seed`, then Lloyd's iterations until no label changes (at most 300). A cluster
/// that loses every member keeps its centre. Labels `0..k`.
pub(crate) fn kmeans(points: &[f64], dim: usize, k: usize, seed: u64) -> Vec<i32> {
    use rand::{Rng, SeedableRng};
    let n = points.len() / dim.max(1);
    let point = |r: usize| &points[r * dim..(r + 1) * dim];
    let dist2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let k = k.clamp(1, n.max(1));
    let mut centres: Vec<Vec<f64>> = vec![point(rng.random_range(0..n)).to_vec()];
    let mut nearest: Vec<f64> = (0..n).map(|r| dist2(point(r), &centres[0])).collect();
    while centres.len() < k {
        let total: f64 = nearest.iter().sum();
        let pick = if total > 0.0 {
            let mut target = rng.random::<f64>() * total;
            nearest
                .iter()
                .position(|&d| {
                    target -= d;
                    target < 0.0
                })
                .unwrap_or(n - 1)
        } else {
            rng.random_range(0..n)
        };
        let c = point(pick).to_vec();
        nearest.par_iter_mut().enumerate().for_each(|(r, d)| *d = d.min(dist2(point(r), &c)));
        centres.push(c);
    }
    let closest = |r: usize, centres: &[Vec<f64>]| -> i32 {
        let mut best = (f64::INFINITY, 0);
        for (j, c) in centres.iter().enumerate() {
            let d = dist2(point(r), c);
            if d < best.0 {
                best = (d, j);
            }
        }
        best.1 as i32
    };
    let mut labels: Vec<i32> = (0..n).into_par_iter().map(|r| closest(r, &centres)).collect();
    for _ in 0..300 {
        let mut sums = vec![vec![0.0; dim]; k];
        let mut counts = vec![0usize; k];
        for (r, &l) in labels.iter().enumerate() {
            counts[l as usize] += 1;
            sums[l as usize].iter_mut().zip(point(r)).for_each(|(s, x)| *s += x);
        }
        for ((c, s), &m) in centres.iter_mut().zip(sums).zip(&counts) {
            if m > 0 {
                *c = s.into_iter().map(|x| x / m as f64).collect();
            }
        }
        let next: Vec<i32> = (0..n).into_par_iter().map(|r| closest(r, &centres)).collect();
        if next == labels {
            break;
        }
        labels = next;
    }
    labels
}

/// `m` of the rows `0..n`, drawn with `seed` (a partial Fisher–Yates shuffle), in row order.
fn sample_rows(n: usize, m: usize, seed: u64) -> Vec<usize> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut all: Vec<usize> = (0..n).collect();
    for i in 0..m {
        let j = rng.random_range(i..n);
        all.swap(i, j);
    }
    let mut rows = all[..m].to_vec();
    rows.sort_unstable();
    rows
}

/// Per-dimension mean and inverse standard deviation (population) over `rows`, 0 for constant
/// dimensions.
fn moments(features: &Columns<f64>, rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let d = features.dim;
    let n = rows.len();
    let mut mean = vec![0.0; d];
    for &r in rows {
        mean.iter_mut().zip(features.row(r)).for_each(|(m, x)| *m += x);
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);
    let mut var = vec![0.0; d];
    for &r in rows {
        var.iter_mut().zip(features.row(r)).zip(&mean).for_each(|((v, x), m)| *v += (x - m) * (x - m));
    }
    // A spread below this is rounding noise of a constant column, not a feature.
    let inv_std = var
        .iter()
        .zip(&mean)
        .map(|(v, m)| {
            let sd = (v / n as f64).sqrt();
            if sd > 1e-12 * m.abs().max(1.0) {
                1.0 / sd
            } else {
                0.0
            }
        })
        .collect();
    (mean, inv_std)
}

/// The `keep` leading eigenvectors of the z-scored features' covariance (over `rows`), largest eigenvalue
/// first, each signed so its largest-magnitude entry is positive (a fixed orientation makes the
/// projection reproducible).
fn principal_axes(
    features: &Columns<f64>,
    rows: &[usize],
    mean: &[f64],
    inv_std: &[f64],
    keep: usize,
) -> Vec<Vec<f64>> {
    let d = features.dim;
    let n = rows.len();
    let z = DMatrix::from_fn(n, d, |r, c| (features.row(rows[r])[c] - mean[c]) * inv_std[c]);
    let cov = (z.transpose() * &z) / n as f64;
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..d).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]).then(a.cmp(&b)));
    order
        .into_iter()
        .take(keep.min(d))
        .map(|j| {
            let mut axis: Vec<f64> = eig.eigenvectors.column(j).iter().copied().collect();
            let lead = axis.iter().copied().fold(0.0f64, |best, x| if x.abs() > best.abs() { x } else { best });
            if lead < 0.0 {
                axis.iter_mut().for_each(|x| *x = -*x);
            }
            axis
        })
        .collect()
}

impl Symbolizer {
    /// The symbols: `c0, c1, …` and, if some fitted step was noise under
    /// [`NoisePolicy::OwnSymbol`], [`NOISE_SYMBOL`] last.
    pub fn inputs(&self) -> &Alphabet<String> {
        &self.inputs
    }

    /// The symbolizer as JSON (`"format": "enap.symbolizer"`, version 1): the normalisation,
    /// the principal axes and the centroids, enough to symbolize new steps the same way.
    pub fn to_json_string(&self) -> String {
        let file = SymbolizerFile {
            format: "enap.symbolizer".into(),
            version: 1,
            inputs: self.inputs.symbols().to_vec(),
            mean: self.mean.clone(),
            inv_std: self.inv_std.clone(),
            components: self.components.clone(),
            centroids: self.centroids.clone(),
        };
        serde_json::to_string_pretty(&file).expect("plain numbers and strings serialise") + "\n"
    }

    /// Reads a symbolizer written by [`Symbolizer::to_json_string`].
    ///
    /// # Errors
    /// [`SymbolizeError::BadFile`] naming what is wrong: not JSON of that shape, another format
    /// or version, sizes that do not fit together, non-finite numbers.
    pub fn from_json_str(text: &str) -> Result<Self, SymbolizeError> {
        // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let bad = |m: String| SymbolizeError::BadFile(m);
        let f: SymbolizerFile = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        if f.format != "enap.symbolizer" {
            return Err(bad(format!("format is `{}`, expected `enap.symbolizer`", f.format)));
        }
        if f.version != 1 {
            return Err(bad(format!("version {} is not supported (this enap reads version 1)", f.version)));
        }
        let d = f.mean.len();
        if d == 0 || f.inv_std.len() != d {
            return Err(bad(format!(
                "`mean` has {d} values and `inv_std` {}: both need the feature width",
                f.inv_std.len()
            )));
        }
        if f.components.is_empty() {
            return Err(bad("`components` is empty".into()));
        }
        if let Some(i) = f.components.iter().position(|c| c.len() != d) {
            return Err(bad(format!("components[{i}] has {} values, expected {d}", f.components[i].len())));
        }
        let k = f.components.len();
        if f.centroids.is_empty() {
            return Err(bad("`centroids` is empty".into()));
        }
        if let Some(i) = f.centroids.iter().position(|c| c.len() != k) {
            return Err(bad(format!(
                "centroids[{i}] has {} values, expected {k} (one per component)",
                f.centroids[i].len()
            )));
        }
        let clusters = f.centroids.len();
        let names_fit =
            f.inputs.len() == clusters || (f.inputs.len() == clusters + 1 && f.inputs[clusters] == NOISE_SYMBOL);
        if !names_fit {
            return Err(bad(format!(
                "{} inputs for {clusters} centroids: expected one per centroid, then optionally `{NOISE_SYMBOL}`",
                f.inputs.len()
            )));
        }
        let numbers =
            f.mean.iter().chain(&f.inv_std).chain(f.components.iter().flatten()).chain(f.centroids.iter().flatten());
        if numbers.clone().any(|x| !x.is_finite()) {
            return Err(bad("a number is not finite".into()));
        }
        let mut inputs = Alphabet::default();
        for name in f.inputs {
            if inputs.contains(&name) {
                return Err(bad(format!("input `{name}` appears twice")));
            }
            inputs.insert(name);
        }
        Ok(Symbolizer { mean: f.mean, inv_std: f.inv_std, components: f.components, centroids: f.centroids, inputs })
    }

    /// Number of feature dimensions expected.
    pub fn feature_dim(&self) -> usize {
        self.mean.len()
    }

    /// Number of clusters (one centroid each).
    pub fn clusters(&self) -> usize {
        self.centroids.len()
    }

    /// The centroid of symbol `symbol` in the projected space ([`Symbolizer::project`]);
    /// `None` for [`NOISE_SYMBOL`], which has none.
    pub fn centroid(&self, symbol: SymbolIdx) -> Option<&[f64]> {
        self.centroids.get(symbol.index()).map(Vec::as_slice)
    }

    /// Principal components the features are projected onto.
    pub fn pca_dims(&self) -> usize {
        self.components.len()
    }

    /// A feature vector in the projected, z-scored space the clusters live in.
    ///
    /// # Errors
    /// [`SymbolizeError::BadFeatures`] for a wrong length or a non-finite value.
    pub fn project(&self, features: &[f64]) -> Result<Vec<f64>, SymbolizeError> {
        if features.len() != self.feature_dim() {
            return Err(SymbolizeError::BadFeatures(format!(
                "expected {} values, got {}",
                self.feature_dim(),
                features.len()
            )));
        }
        if let Some(i) = features.iter().position(|x| !x.is_finite()) {
            return Err(SymbolizeError::BadFeatures(format!("value {i} is not finite")));
        }
        Ok(self.project_unchecked(features))
    }

    fn project_unchecked(&self, features: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.components.len()];
        self.project_into(features, &mut out);
        out
    }

    fn project_into(&self, features: &[f64], out: &mut [f64]) {
        for (o, axis) in out.iter_mut().zip(&self.components) {
            *o = axis
                .iter()
                .zip(features)
                .zip(self.mean.iter().zip(&self.inv_std))
                .map(|((a, x), (m, s))| a * (x - m) * s)
                .sum();
        }
    }

    /// The cluster whose centroid is nearest to a projected point (ties: the lower number).
    fn nearest(&self, point: &[f64]) -> usize {
        let dist2 = |c: &[f64]| c.iter().zip(point).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        let mut best = (f64::INFINITY, 0);
        for (i, c) in self.centroids.iter().enumerate() {
            let d = dist2(c);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The symbol of a step not in the fitted data: its nearest cluster centroid. (Noise is a
    /// verdict on the fitted data's density, so a single new step is never noise.)
    ///
    /// # Errors
    /// [`SymbolizeError::BadFeatures`] for a wrong length or a non-finite value.
    pub fn assign(&self, features: &[f64]) -> Result<SymbolIdx, SymbolizeError> {
        Ok(SymbolIdx(self.nearest(&self.project(features)?) as u32))
    }

    /// Every step of `data` symbolized with [`Symbolizer::assign`] (its own symbols, if any, are
    /// replaced).
    ///
    /// # Errors
    /// [`SymbolizeError::NoFeatures`], or [`SymbolizeError::BadFeatures`] when the feature width
    /// differs from the fitted data's.
    pub fn symbolize(&self, data: Dataset) -> Result<Dataset, SymbolizeError> {
        let features = data.features().ok_or(SymbolizeError::NoFeatures)?;
        let symbols = (0..data.num_steps()).map(|r| self.assign(features.row(r))).collect::<Result<Vec<_>, _>>()?;
        data.with_symbols(self.inputs.clone(), symbols).map_err(|e| SymbolizeError::BadFeatures(e.to_string()))
    }
}

/// Fits a symbolizer on `data`'s features and returns the dataset with those symbols as its
/// inputs, together with the fit.
///
/// # Errors
/// [`SymbolizeError::NoFeatures`] when the dataset has no features, and those of
/// [`SymbolizerConfig::fit`].
pub fn symbolize_dataset(data: Dataset, config: &SymbolizerConfig) -> Result<(Dataset, Symbolization), SymbolizeError> {
    let fit = config.fit(data.features().ok_or(SymbolizeError::NoFeatures)?)?;
    let inputs = fit.symbolizer.inputs().clone();
    let data =
        data.with_symbols(inputs, fit.symbols.clone()).map_err(|e| SymbolizeError::BadFeatures(e.to_string()))?;
    Ok((data, fit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `per` points around each of `centres` (uniform noise of half-width `spread`), in 6-d:
    /// the centre's coordinates in the first 3, a constant in dimension 4, two mixtures of them
    /// in the last two. (Pure-noise dimensions would be scaled up to the clusters' spread by
    /// the z-scoring.)
    fn blobs(centres: &[[f64; 3]], per: usize, spread: f64, seed: u64) -> (Columns<f64>, Vec<usize>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (mut data, mut truth) = (Vec::new(), Vec::new());
        for _ in 0..per {
            for (c, centre) in centres.iter().enumerate() {
                for x in centre {
                    data.push(x + rng.random_range(-spread..spread));
                }
                data.push(7.0);
                data.push(centre[0] - centre[1] + rng.random_range(-spread..spread));
                data.push(2.0 * centre[2] + rng.random_range(-spread..spread));
                truth.push(c);
            }
        }
        (Columns { dim: 6, data }, truth)
    }

    #[test]
    fn well_separated_blobs_become_one_symbol_each_in_order_of_appearance() {
        let centres = [[5.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 5.0], [5.0, 5.0, 5.0]];
        let (features, truth) = blobs(&centres, 60, 0.4, 1);
        let fit = SymbolizerConfig::default().fit(&features).unwrap();
        assert_eq!(fit.symbolizer.clusters(), 4);
        assert_eq!(fit.noise_steps, 0, "no outliers in uniform blobs this tight");
        assert_eq!((fit.min_cluster_size, fit.min_samples), (10, 3), "max(10, round(0.035·240)), max(2, round(2.5))");
        assert_eq!(fit.symbolizer.pca_dims(), 6, "6 dimensions, all kept");
        assert_eq!(fit.symbolizer.inputs().symbols(), ["c0", "c1", "c2", "c3"]);
        // Rows alternate blob 0, 1, 2, 3, so first appearance numbers them 0..4.
        let symbols: Vec<usize> = fit.symbols.iter().map(|s| s.index()).collect();
        assert_eq!(symbols, truth);
        // New points go to the nearest centroid, whatever their distance.
        let s = &fit.symbolizer;
        assert_eq!(s.assign(&[4.8, 0.3, 0.1, 7.0, 0.0, 0.0]).unwrap(), SymbolIdx(0));
        assert_eq!(s.assign(&[6.0, 6.0, 4.0, 7.0, 0.0, 0.0]).unwrap(), SymbolIdx(3));
        assert!(matches!(s.assign(&[1.0; 5]), Err(SymbolizeError::BadFeatures(_))));
        assert!(matches!(s.assign(&[f64::NAN, 0.0, 0.0, 7.0, 0.0, 0.0]), Err(SymbolizeError::BadFeatures(_))));
        // Same data, same bytes.
        assert_eq!(SymbolizerConfig::default().fit(&features).unwrap(), fit);
    }

    #[test]
    fn noise_is_its_own_symbol_or_joins_the_nearest_cluster() {
        let (mut features, _) = blobs(&[[5.0, 0.0, 0.0], [0.0, 5.0, 0.0]], 40, 0.3, 2);
        // Two far outliers, one near each blob's side.
        features.data.extend([30.0, 0.0, 0.0, 7.0, 0.0, 0.0, 0.0, 30.0, 0.0, 7.0, 0.0, 0.0]);
        let own = SymbolizerConfig::default().fit(&features).unwrap();
        assert_eq!(own.symbolizer.clusters(), 2);
        assert_eq!(own.noise_steps, 2);
        assert_eq!(own.symbolizer.inputs().symbols(), ["c0", "c1", "noise"]);
        assert_eq!(own.symbols[80..], [SymbolIdx(2), SymbolIdx(2)]);
        let nearest =
            SymbolizerConfig { noise: NoisePolicy::NearestCluster, ..Default::default() }.fit(&features).unwrap();
        assert_eq!(nearest.symbolizer.inputs().symbols(), ["c0", "c1"]);
        assert_eq!(nearest.symbols[80..], [SymbolIdx(0), SymbolIdx(1)]);
        assert_eq!(nearest.symbols[..80], own.symbols[..80]);
        // K-means at HDBSCAN's count (2): every step clustered, the outliers with their blob.
        let km = SymbolizerConfig { kmeans: true, ..Default::default() };
        let fit = km.fit(&features).unwrap();
        assert_eq!((fit.symbolizer.inputs().symbols(), fit.noise_steps), (&["c0".to_string(), "c1".into()][..], 2));
        assert_eq!(fit.symbols, nearest.symbols);
        assert_eq!(km.fit(&features).unwrap(), fit, "seeded: the same labels and centroids");
    }

    #[test]
    fn kmeans_finds_separated_groups_from_any_seed() {
        let centres = [[5.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 5.0]];
        let (features, truth) = blobs(&centres, 30, 0.4, 4);
        for seed in 0..5 {
            let labels = kmeans(&features.data, 6, 3, seed);
            let labels: Vec<usize> = labels.iter().map(|&l| l as usize).collect();
            assert_eq!(crate::robot::metrics::adjusted_rand_index(&labels, &truth), 1.0, "seed {seed}");
        }
    }

    #[test]
    fn degenerate_inputs_are_errors_not_garbage() {
        let (features, _) = blobs(&[[1.0, 0.0, 0.0]], 5, 0.3, 3);
        // 5 points, min_cluster_size 10: all noise.
        assert_eq!(
            SymbolizerConfig::default().fit(&features),
            Err(SymbolizeError::NoClusters { steps: 5, min_cluster_size: 10, min_samples: 3 })
        );
        let bad = |c: SymbolizerConfig| matches!(c.fit(&features), Err(SymbolizeError::BadConfig(_)));
        assert!(bad(SymbolizerConfig { min_cluster_size: Some(1), ..Default::default() }));
        assert!(bad(SymbolizerConfig { min_samples: Some(0), ..Default::default() }));
        assert!(bad(SymbolizerConfig { epsilon: -1.0, ..Default::default() }));
        assert!(bad(SymbolizerConfig { pca_dims: 0, ..Default::default() }));
        let empty = Columns { dim: 3, data: vec![] };
        assert!(matches!(SymbolizerConfig::default().fit(&empty), Err(SymbolizeError::BadFeatures(_))));
    }

    #[test]
    fn a_saved_symbolizer_reads_back_and_bad_files_say_why() {
        let (mut features, _) = blobs(&[[5.0, 0.0, 0.0], [0.0, 5.0, 0.0]], 40, 0.3, 2);
        features.data.extend([30.0, 0.0, 0.0, 7.0, 0.0, 0.0]);
        let s = SymbolizerConfig::default().fit(&features).unwrap().symbolizer;
        assert_eq!(s.inputs().symbols(), ["c0", "c1", "noise"]);
        let text = s.to_json_string();
        let back = Symbolizer::from_json_str(&text).unwrap();
        assert_eq!(back, s, "float_roundtrip keeps every bit");
        assert_eq!(back.to_json_string(), text);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let edit = |f: &dyn Fn(&mut serde_json::Value)| {
            let mut w = v.clone();
            f(&mut w);
            match Symbolizer::from_json_str(&w.to_string()) {
                Err(SymbolizeError::BadFile(m)) => m,
                other => panic!("accepted: {other:?}"),
            }
        };
        assert!(edit(&|w| w["format"] = "enap.pmm".into()).contains("expected `enap.symbolizer`"));
        assert!(edit(&|w| w["version"] = 2.into()).contains("version 2"));
        assert!(edit(&|w| w["inv_std"] = serde_json::json!([1.0])).contains("`inv_std` 1"));
        assert!(
            edit(&|w| w["components"][1] = serde_json::json!([1.0])).contains("components[1] has 1 values, expected 6")
        );
        assert!(edit(&|w| w["centroids"][0] = serde_json::json!([1.0])).contains("centroids[0] has 1 values"));
        assert!(edit(&|w| w["inputs"] = serde_json::json!(["c0"])).contains("1 inputs for 2 centroids"));
        assert!(edit(&|w| w["inputs"] = serde_json::json!(["c0", "c0"])).contains("`c0` appears twice"));
        assert!(edit(&|w| w["mean"][0] = serde_json::Value::Null).contains("invalid type: null"));
        assert!(matches!(Symbolizer::from_json_str("{"), Err(SymbolizeError::BadFile(_))));
    }

    #[test]
    fn principal_axes_follow_the_spread_and_have_a_fixed_sign() {
        // Points on the line y = -x, z constant: the first axis is ±(1, -1, 0)/√2, signed so
        // the larger-magnitude entry is positive; the constant dimension gets weight 0.
        let mut data = Vec::new();
        for i in 0..50 {
            let t = i as f64 / 10.0;
            data.extend([t, -t, 3.0]);
        }
        let features = Columns { dim: 3, data };
        let rows: Vec<usize> = (0..50).collect();
        let (mean, inv_std) = moments(&features, &rows);
        let axes = principal_axes(&features, &rows, &mean, &inv_std, 1);
        assert_eq!(axes.len(), 1);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let a = &axes[0];
        assert_eq!(inv_std[2], 0.0);
        assert!(a[2].abs() < 1e-9, "{a:?}");
        assert!((a[0].abs() - h).abs() < 1e-9 && (a[1].abs() - h).abs() < 1e-9, "{a:?}");
        assert!(a[0] * a[1] < 0.0);
        assert!(a.iter().copied().fold(0.0f64, |b, x| if x.abs() > b.abs() { x } else { b }) > 0.0);
    }
}
