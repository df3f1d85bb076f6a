//! Reading and writing trajectory datasets ([`crate::data::Dataset`]): recorded episodes of
//! (input symbol, continuous action) steps.
//!
//! Use this module to load demonstrations for the extended L* ([`crate::learn::extended`]) and
//! the passive learners. Two file formats are read (see the book's *Models and file formats* chapter):
//!
//! - **JSON Lines** (`.jsonl`, `.ndjson`, `.json`): one episode per line,
//!   `{"id": "ep0", "steps": [{"input": "c0", "action": [0.0, 1.0]}, ...]}`, read by
//!   [`crate::io::jsonl`] (its rules: unknown fields and non-finite numbers are errors). Every
//!   step needs an `action`; a step may carry `"features"` instead of `"input"` (to be
//!   symbolized later), an `"embedding"` (a history embedding computed elsewhere) and a `"phase"`.
//! - **NumPy `.npz`**: flat arrays over all N steps: `actions` \[N, d\], `inputs` \[N\] integer symbol
//!   ids (optional `input_names` \[K\] strings) or `features` \[N, f\], optional `embeddings` \[N, e\],
//!   and `episode_starts` \[E\] (index of each episode's first step). Without `input_names` a
//!   symbol id `k` is named `"k"`.
//!
//! The [`Dataset`] is stored column-wise (one flat array per field, episodes as offsets), so a
//! million steps cost a few flat allocations. Build one in code with [`Dataset::from_episodes`]
//! (row form, validated like a file) or [`Dataset::from_columns`].
//!
//! Every validation error is an [`IoError`] naming the file and, with [`Location::Episode`], the
//! episode (its id) and step: non-finite numbers, ragged dimensions, unknown symbols, empty
//! episodes, missing fields, an empty dataset.

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use super::jsonl::EpisodeRecord;
use super::{IoError, Location};
use crate::automata::{Alphabet, SymbolIdx};
use crate::data::dataset::{err_at, ColumnBuilder};
pub use crate::data::dataset::{symbol_counts, Columns, Dataset, Episode, EpisodeRef, Step};

impl Dataset {
    /// Reads a dataset, choosing the format by extension: `.npz` is NumPy, anything else JSON Lines.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("npz") => read_npz(path),
            _ => read_jsonl(path),
        }
    }

    /// Writes the dataset as JSON Lines (one episode per line, fields in the order of
    /// the book's *Models and file formats* chapter); the same dataset always gives the same bytes.
    pub fn write_jsonl(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let path = path.as_ref();
        let werr = |e: std::io::Error| IoError::new(path, Location::File, format!("cannot write: {e}"));
        crate::io::write_atomic(path, self.to_jsonl_string()).map_err(werr)
    }

    /// The dataset as JSON Lines text.
    pub fn to_jsonl_string(&self) -> String {
        let mut out = String::new();
        for ep in self.to_episodes() {
            let steps: Vec<serde_json::Value> = ep
                .steps
                .iter()
                .map(|s| {
                    let mut m = serde_json::Map::new();
                    if let Some(i) = &s.input {
                        m.insert("input".into(), i.clone().into());
                    }
                    m.insert("action".into(), s.action.clone().into());
                    if let Some(f) = &s.features {
                        m.insert("features".into(), f.clone().into());
                    }
                    if let Some(f) = &s.embedding {
                        m.insert("embedding".into(), f.clone().into());
                    }
                    if let Some(p) = &s.phase {
                        m.insert("phase".into(), p.clone().into());
                    }
                    serde_json::Value::Object(m)
                })
                .collect();
            let line = serde_json::json!({ "id": ep.id, "steps": steps });
            out.push_str(&line.to_string());
            out.push('\n');
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// JSON Lines

/// Reads a JSON Lines dataset (through [`crate::io::jsonl`], the one trajectory reader).
pub fn read_jsonl(path: impl AsRef<Path>) -> Result<Dataset, IoError> {
    let path = path.as_ref();
    let mut b = ColumnBuilder::new(path);
    super::jsonl::read_episodes(path, |ep| push_episode(&mut b, ep))?;
    b.finish()
}

/// Parses JSON Lines text; `path` names the source in error messages.
pub fn parse_jsonl(text: &str, path: impl AsRef<Path>) -> Result<Dataset, IoError> {
    let path = path.as_ref();
    let mut b = ColumnBuilder::new(path);
    super::jsonl::parse_episodes(text, path, |ep| push_episode(&mut b, ep))?;
    b.finish()
}

/// The dataset's view of an episode: every step has an `action` and an `input` or `features`.
fn push_episode(b: &mut ColumnBuilder<'_>, ep: EpisodeRecord) -> Result<(), IoError> {
    b.begin_episode(ep.id, Some(ep.line))?;
    for (t, s) in ep.steps.into_iter().enumerate() {
        let Some(action) = s.action else {
            return Err(b.err(Some(t), "missing field `action`"));
        };
        let embedding: Option<Vec<f32>> = s.embedding.map(|v| v.into_iter().map(|x| x as f32).collect());
        b.push_step(t, s.input.as_deref(), &action, s.features.as_deref(), embedding.as_deref())?;
        b.push_phase(t, s.phase.as_deref())?;
    }
    b.end_episode()
}

// ---------------------------------------------------------------------------------------------
// NumPy .npz

/// Reads a NumPy `.npz` dataset (arrays as described in the module docs).
///
/// Every array's header is checked against the data the archive actually holds before anything
/// is allocated for it: a shape that needs more bytes than are there is "truncated", bytes past
/// it are "extra data"; bad magic bytes and unknown header versions are named as such.
pub fn read_npz(path: impl AsRef<Path>) -> Result<Dataset, IoError> {
    let path = path.as_ref();
    let file_err = |m: String| IoError::new(path, Location::File, m);
    let f = File::open(path).map_err(|e| file_err(format!("cannot read dataset: {e}")))?;
    let mut zip = zip::ZipArchive::new(f).map_err(|e| file_err(format!("not a NumPy .npz archive: {e}")))?;
    let names: Vec<String> =
        zip.file_names().filter_map(Result::ok).map(|n| n.strip_suffix(".npy").unwrap_or(&n).to_string()).collect();
    let has = |n: &str| names.iter().any(|x| x == n);
    let mut read = |name: &str| -> Result<NpyArray, IoError> {
        let npy = format!("{name}.npy");
        let member = if zip.index_for_name(&npy).is_some() { npy } else { name.to_string() };
        let entry = zip.by_name(&member).map_err(|e| file_err(format!("cannot read array `{name}`: {e}")))?;
        // The entry's declared size bounds what is read, whatever its data decompresses to.
        let declared = entry.size();
        read_npy(entry, declared).map_err(|m| file_err(format!("array `{name}`: {m}")))
    };
    let floats2 = |a: NpyArray, name: &str| -> Result<(usize, usize, Vec<f64>), String> {
        match a.shape[..] {
            [r, c] => Ok((
                r,
                c,
                a.floats().ok_or_else(|| format!("array `{name}` must be float32 or float64, is {}", a.descr))?,
            )),
            _ => Err(format!("array `{name}` must be two-dimensional [N, d], has shape {:?}", a.shape)),
        }
    };
    let ints1 = |a: NpyArray, name: &str| -> Result<Vec<i128>, String> {
        if a.shape.len() != 1 {
            return Err(format!("array `{name}` must be one-dimensional, has shape {:?}", a.shape));
        }
        a.ints().ok_or_else(|| format!("array `{name}` must be an integer array, is {}", a.descr))
    };
    if !has("actions") {
        return Err(file_err("missing array `actions` ([N, d] float)".into()));
    }
    if !has("episode_starts") {
        return Err(file_err("missing array `episode_starts` ([E] int, index of each episode's first step)".into()));
    }
    let (n, d, actions) = floats2(read("actions")?, "actions").map_err(file_err)?;
    let starts = ints1(read("episode_starts")?, "episode_starts").map_err(file_err)?;
    if starts.is_empty() || n == 0 {
        return Err(file_err("dataset has no episodes".into()));
    }
    if starts[0] != 0 {
        return Err(file_err(format!("episode_starts[0] must be 0, found {}", starts[0])));
    }
    let ids: Vec<String> = (0..starts.len()).map(|e| e.to_string()).collect();
    let mut offsets = Vec::with_capacity(starts.len() + 1);
    for (e, &s) in starts.iter().enumerate() {
        let next = starts.get(e + 1).copied().unwrap_or(n as i128);
        if next > n as i128 {
            return Err(file_err(format!("episode_starts[{}] = {next} is past the last step ({n} steps)", e + 1)));
        }
        if next < s {
            return Err(file_err(format!("episode_starts must increase: [{e}] = {s}, [{}] = {next}", e + 1)));
        }
        if next == s {
            return Err(err_at(path, &ids[e], None, "episode has no steps"));
        }
        offsets.push(s as usize);
    }
    offsets.push(n);

    let (inputs, symbols) = if has("inputs") {
        let raw = ints1(read("inputs")?, "inputs").map_err(file_err)?;
        if raw.len() != n {
            return Err(file_err(format!("array `inputs` has {} entries, `actions` has {n} rows", raw.len())));
        }
        let names = if has("input_names") {
            let a = read("input_names")?;
            Some(a.strings().map_err(|m| file_err(format!("array `input_names`: {m}")))?)
        } else {
            None
        };
        let locate = |row: usize| {
            let e = offsets.partition_point(|&o| o <= row) - 1;
            (e, row - offsets[e])
        };
        // Without names the alphabet is 0..=max id; it cannot need more symbols than the
        // file has steps (or a small fixed number), so a lone huge id is an error, not a
        // gigabyte alphabet.
        let max_k = n.max(MAX_UNNAMED_SYMBOLS) as i128;
        if let Some(row) = raw.iter().position(|&x| x < 0) {
            let (e, t) = locate(row);
            return Err(err_at(path, &ids[e], Some(t), format!("symbol id {} is negative", raw[row])));
        }
        let k = match &names {
            Some(v) => v.len() as i128,
            None => {
                if let Some(row) = raw.iter().position(|&x| x >= max_k) {
                    let (e, t) = locate(row);
                    return Err(err_at(
                        path,
                        &ids[e],
                        Some(t),
                        format!(
                            "symbol id {} is too large: without `input_names` the ids must be below {max_k} (the \
                             number of steps, or {MAX_UNNAMED_SYMBOLS}); add `input_names` or number the symbols densely",
                            raw[row]
                        ),
                    ));
                }
                raw.iter().copied().max().unwrap_or(0) + 1
            }
        };
        if let Some(row) = raw.iter().position(|&x| x >= k) {
            let (e, t) = locate(row);
            let msg = match &names {
                Some(v) => format!("unknown symbol {}: `input_names` has {} names", raw[row], v.len()),
                None => unreachable!("k is one past the largest id"),
            };
            return Err(err_at(path, &ids[e], Some(t), msg));
        }
        let alphabet = match names {
            Some(v) => {
                let a = Alphabet::new(v.iter().cloned());
                if a.len() != v.len() {
                    return Err(file_err("`input_names` repeats a name".into()));
                }
                a
            }
            None => Alphabet::new((0..k).map(|i| i.to_string())),
        };
        (alphabet, Some(raw.into_iter().map(|x| SymbolIdx(x as u32)).collect()))
    } else {
        (Alphabet::default(), None)
    };
    let features = if has("features") {
        let (r, c, data) = floats2(read("features")?, "features").map_err(file_err)?;
        if r != n {
            return Err(file_err(format!("array `features` has {r} rows, `actions` has {n}")));
        }
        Some(Columns { dim: c, data })
    } else {
        None
    };
    if symbols.is_none() && features.is_none() {
        return Err(file_err("missing array `inputs` ([N] int symbol ids) or `features` ([N, f] float)".into()));
    }
    let embeddings = if has("embeddings") {
        let (r, c, data) = floats2(read("embeddings")?, "embeddings").map_err(file_err)?;
        if r != n {
            return Err(file_err(format!("array `embeddings` has {r} rows, `actions` has {n}")));
        }
        Some(Columns { dim: c, data: data.into_iter().map(|x| x as f32).collect() })
    } else {
        None
    };
    let mut ds = Dataset::from_columns(
        path,
        inputs,
        ids,
        offsets,
        Columns { dim: d, data: actions },
        symbols,
        features,
        embeddings,
    )?;
    if has("phases") {
        let raw = ints1(read("phases")?, "phases").map_err(file_err)?;
        let names = if has("phase_names") {
            read("phase_names")?.strings().map_err(|m| file_err(format!("array `phase_names`: {m}")))?
        } else {
            Vec::new()
        };
        if raw.len() != n {
            return Err(file_err(format!("array `phases` has {} entries, `actions` has {n} rows", raw.len())));
        }
        if let Some(row) = raw.iter().position(|&x| x < 0 || x >= names.len() as i128) {
            let (e, t) = ds.locate(row);
            return Err(err_at(
                path,
                &ds.episode_ids()[e].clone(),
                Some(t),
                format!("phase {} has no name in `phase_names`", raw[row]),
            ));
        }
        ds.set_phases(Alphabet::new(names), raw.into_iter().map(|x| SymbolIdx(x as u32)).collect());
    }
    Ok(ds)
}

/// The bytes of a `.npy` array (format 1.0) with this dtype (`<f8`, `<i8`, `<U4`, ...), shape
/// and raw data (row-major, in the dtype's byte order): what [`Dataset::write_npz`] stores, and a
/// way to build archives in tests and tools. The shape is not checked against the data.
pub fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let dims = match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {dims}, }}");
    // Pad with spaces so that magic + length + header + newline is a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

fn f64_bytes(xs: &[f64]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn i64_bytes(xs: impl Iterator<Item = i64>) -> Vec<u8> {
    xs.flat_map(|x| x.to_le_bytes()).collect()
}

/// The bytes of a `.npy` array of unicode strings (`<U{width}`, as numpy writes
/// `np.array(["c0", ...])`).
pub fn npy_string_bytes(names: &[impl AsRef<str>]) -> Vec<u8> {
    let names: Vec<&str> = names.iter().map(AsRef::as_ref).collect();
    let width = names.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(1);
    let mut data = Vec::with_capacity(names.len() * width * 4);
    for s in &names {
        let n = s.chars().count();
        data.extend(s.chars().flat_map(|c| (c as u32).to_le_bytes()));
        data.extend(std::iter::repeat_n(0u8, (width - n) * 4));
    }
    npy_bytes(&format!("<U{width}"), &[names.len()], &data)
}

impl Dataset {
    /// Writes the dataset as a NumPy `.npz` archive (the arrays of the module docs, plus
    /// `phases` \[N\] and `phase_names` \[P\] when the dataset has ground-truth phases). The
    /// archive is stored uncompressed with fixed timestamps: the same dataset gives the same bytes.
    pub fn write_npz(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let path = path.as_ref();
        let werr = |e: String| IoError::new(path, Location::File, format!("cannot write: {e}"));
        let n = self.num_steps();
        let mut members: Vec<(&str, Vec<u8>)> = Vec::new();
        members.push(("actions", npy_bytes("<f8", &[n, self.actions().dim], &f64_bytes(&self.actions().data))));
        let starts = self.offsets()[..self.offsets().len() - 1].iter().map(|&o| o as i64);
        members.push(("episode_starts", npy_bytes("<i8", &[self.num_episodes()], &i64_bytes(starts))));
        if let Some(f) = self.features() {
            members.push(("features", npy_bytes("<f8", &[n, f.dim], &f64_bytes(&f.data))));
        }
        if let Some(s) = self.symbols() {
            members.push(("inputs", npy_bytes("<i8", &[n], &i64_bytes(s.iter().map(|x| x.0 as i64)))));
            members.push(("input_names", npy_string_bytes(self.inputs().symbols())));
        }
        if let Some(e) = self.embeddings() {
            let data: Vec<u8> = e.data.iter().flat_map(|x| x.to_le_bytes()).collect();
            members.push(("embeddings", npy_bytes("<f4", &[n, e.dim], &data)));
        }
        if let Some((names, p)) = self.phases() {
            members.push(("phases", npy_bytes("<i8", &[n], &i64_bytes(p.iter().map(|x| x.0 as i64)))));
            members.push(("phase_names", npy_string_bytes(names.symbols())));
        }
        // Through a temporary file: a failed write leaves the old file, not half an archive.
        super::write_atomic_with(path, |w| {
            let mut zip = zip::ZipWriter::new(w);
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Stored)
                .last_modified_time(zip::DateTime::default());
            for (name, bytes) in members {
                zip.start_file(format!("{name}.npy"), opts).map_err(std::io::Error::other)?;
                zip.write_all(&bytes)?;
            }
            zip.finish().map_err(std::io::Error::other)?;
            Ok(())
        })
        .map_err(|e| werr(e.to_string()))
    }
}

/// Without `input_names`, symbol ids up to this many are accepted however few steps there are.
pub const MAX_UNNAMED_SYMBOLS: usize = 1 << 16;

/// One `.npy` array: its dtype, shape and raw bytes (row-major).
struct NpyArray {
    descr: String,
    /// `f`, `i`, `u`, `U` (UTF-32 strings) or `S` (byte strings).
    kind: char,
    item: usize,
    big_endian: bool,
    shape: Vec<usize>,
    data: Vec<u8>,
}

/// The most bytes one array of an `.npz` may hold (4 GiB): a bound on what a crafted archive
/// (a "zip bomb") can make the reader decompress and allocate, whatever its headers declare.
pub const MAX_NPZ_ARRAY_BYTES: u64 = 1 << 32;

/// Reads one `.npy` member whose zip entry declares `declared` uncompressed bytes: magic bytes,
/// version, header, then exactly the bytes the header's shape needs, read as they arrive (so a
/// header that lies about its size allocates nothing). At most `declared` bytes (and at most
/// [`MAX_NPZ_ARRAY_BYTES`] of data) are ever decompressed.
fn read_npy(r: impl Read, declared: u64) -> Result<NpyArray, String> {
    let mut r = r.take(declared.saturating_add(1));
    let io = |e: std::io::Error| format!("cannot read: {e}");
    let mut pre = [0u8; 8];
    let got = read_up_to(&mut r, &mut pre).map_err(io)?;
    if got < 8 || &pre[..6] != b"\x93NUMPY" {
        return Err("not a .npy array (bad magic bytes; expected \\x93NUMPY)".into());
    }
    let (major, minor) = (pre[6], pre[7]);
    let len_bytes = match major {
        1 => 2,
        2 | 3 => 4,
        _ => return Err(format!(".npy format version {major}.{minor} is not supported (1.0, 2.0 and 3.0 are)")),
    };
    let mut lb = [0u8; 4];
    if read_up_to(&mut r, &mut lb[..len_bytes]).map_err(io)? < len_bytes {
        return Err("truncated header".into());
    }
    let hlen = u32::from_le_bytes(lb) as usize;
    if hlen > 1 << 20 {
        return Err(format!("header of {hlen} bytes is implausibly long"));
    }
    let mut hb = vec![0u8; hlen];
    if read_up_to(&mut r, &mut hb).map_err(io)? < hlen {
        return Err("truncated header".into());
    }
    let header = String::from_utf8(hb).map_err(|_| "header is not text")?;
    let field = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))?;
        Some(header[i + key.len() + 2..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = field("descr").ok_or("header has no descr")?;
    let descr = descr.strip_prefix('\'').and_then(|d| d.split('\'').next()).ok_or("bad descr")?.to_string();
    let fortran = field("fortran_order").is_some_and(|f| f.starts_with("True"));
    let shape = field("shape").ok_or("header has no shape")?;
    let shape = shape.strip_prefix('(').and_then(|s| s.split(')').next()).ok_or("bad shape")?;
    let shape: Vec<usize> = shape
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().map_err(|_| format!("bad shape ({shape})")))
        .collect::<Result<_, _>>()?;
    let (order, rest) = descr.split_at(descr.chars().next().map_or(0, |c| if "<>|=".contains(c) { 1 } else { 0 }));
    let mut chars = rest.chars();
    let kind = chars.next().ok_or("bad descr")?;
    let width: usize = chars.as_str().parse().map_err(|_| format!("unsupported dtype {descr}"))?;
    let item = if kind == 'U' { width.checked_mul(4).ok_or("bad descr")? } else { width };
    let supported = match kind {
        'f' => matches!(width, 4 | 8),
        'i' | 'u' => matches!(width, 1 | 2 | 4 | 8),
        'U' | 'S' => true,
        _ => false,
    };
    if !supported || item == 0 {
        return Err(format!("unsupported dtype {descr} (float32/64, integers, or strings)"));
    }
    let bytes = shape
        .iter()
        .try_fold(item, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| format!("the header declares shape {shape:?} of {descr}, more bytes than any file holds"))?;
    if bytes as u64 > MAX_NPZ_ARRAY_BYTES {
        return Err(format!(
            "the header declares shape {shape:?} of {descr} ({bytes} bytes), more than the {MAX_NPZ_ARRAY_BYTES} \
             bytes an array may hold"
        ));
    }
    let head = 8 + len_bytes as u64 + hlen as u64;
    if head + bytes as u64 > declared {
        return Err(format!(
            "truncated data: the header declares shape {shape:?} of {descr} ({bytes} bytes), the zip entry holds {}",
            declared.saturating_sub(head)
        ));
    }
    // Read what is there, up to one byte more than the shape needs (to tell extra data).
    let mut data = Vec::new();
    r.by_ref().take(bytes as u64 + 1).read_to_end(&mut data).map_err(io)?;
    if data.len() < bytes {
        return Err(format!(
            "truncated data: the header declares shape {shape:?} of {descr} ({bytes} bytes), the file holds {}",
            data.len()
        ));
    }
    if data.len() > bytes {
        return Err(format!("extra data after the {bytes} bytes that the header's shape {shape:?} of {descr} needs"));
    }
    let mut a = NpyArray { descr: descr.clone(), kind, item, big_endian: order == ">", shape, data };
    if fortran && a.shape.len() == 2 {
        a.transpose();
    }
    Ok(a)
}

/// Reads until `buf` is full or the input ends; the count read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

impl NpyArray {
    fn items(&self) -> impl Iterator<Item = [u8; 8]> + '_ {
        self.data.chunks_exact(self.item.max(1)).map(|c| {
            let mut b = [0u8; 8];
            let n = c.len().min(8);
            if self.big_endian {
                for (i, x) in c[..n].iter().rev().enumerate() {
                    b[i] = *x;
                }
            } else {
                b[..n].copy_from_slice(&c[..n]);
            }
            b
        })
    }

    fn floats(&self) -> Option<Vec<f64>> {
        match (self.kind, self.item) {
            ('f', 8) => Some(self.items().map(f64::from_le_bytes).collect()),
            ('f', 4) => Some(self.items().map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64).collect()),
            _ => None,
        }
    }

    /// Integers, widened so every value is shown as stored (no `u64::MAX` as `-1`).
    fn ints(&self) -> Option<Vec<i128>> {
        let w = self.item as u32 * 8;
        match self.kind {
            'u' => Some(self.items().map(|b| u64::from_le_bytes(b) as i128).collect()),
            'i' => Some(
                self.items()
                    .map(|b| {
                        let v = u64::from_le_bytes(b);
                        // Sign-extend from the item's width.
                        ((v << (64 - w)) as i64 >> (64 - w)) as i128
                    })
                    .collect(),
            ),
            _ => None,
        }
    }

    fn strings(&self) -> Result<Vec<String>, String> {
        if self.shape.len() != 1 {
            return Err(format!("must be one-dimensional, has shape {:?}", self.shape));
        }
        let mut out = Vec::new();
        for raw in self.data.chunks_exact(self.item.max(1)).take(self.shape[0]) {
            let s = match self.kind {
                'U' => raw
                    .chunks_exact(4)
                    .map(|c| {
                        if self.big_endian {
                            u32::from_be_bytes([c[0], c[1], c[2], c[3]])
                        } else {
                            u32::from_le_bytes([c[0], c[1], c[2], c[3]])
                        }
                    })
                    .take_while(|&c| c != 0)
                    .map(|c| char::from_u32(c).ok_or("invalid character"))
                    .collect::<Result<String, _>>()?,
                'S' => {
                    let end = raw.iter().position(|&c| c == 0).unwrap_or(raw.len());
                    String::from_utf8(raw[..end].to_vec()).map_err(|_| "names are not UTF-8")?
                }
                _ => return Err(format!("must be a string array (dtype <U or S), found dtype {}", self.descr)),
            };
            out.push(s);
        }
        Ok(out)
    }

    fn transpose(&mut self) {
        let (r, c) = (self.shape[0], self.shape[1]);
        let it = self.item;
        let mut out = vec![0u8; self.data.len()];
        for i in 0..r {
            for j in 0..c {
                let src = (j * r + i) * it;
                let dst = (i * c + j) * it;
                out[dst..dst + it].copy_from_slice(&self.data[src..src + it]);
            }
        }
        self.data = out;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbered(n: usize) -> Dataset {
        let step = |i: usize, t: usize| Step {
            input: Some(format!("s{}", (i + t) % 3)),
            action: vec![i as f64, t as f64],
            features: None,
            embedding: Some(vec![i as f32; 2]),
            phase: None,
        };
        let episodes =
            (0..n).map(|i| Episode { id: format!("e{i}"), steps: (0..1 + i % 3).map(|t| step(i, t)).collect() });
        Dataset::from_episodes(episodes.collect(), "numbered.jsonl").unwrap()
    }

    #[test]
    fn held_out_split_partitions_the_episodes_in_file_order() {
        let data = numbered(10);
        let (train, held) = data.split_held_out(0.25, 7).unwrap();
        assert_eq!(held.num_episodes(), 3, "0.25 × 10 rounds to 3");
        assert_eq!(train.num_episodes(), 7);
        let mut all: Vec<String> = train.episode_ids().iter().chain(held.episode_ids()).cloned().collect();
        all.sort_by_key(|id| id[1..].parse::<usize>().unwrap());
        assert_eq!(all, data.episode_ids(), "every episode in exactly one part");
        for part in [&train, &held] {
            assert_eq!(part.inputs(), data.inputs(), "one alphabet for both parts");
            for (e, id) in part.episode_ids().iter().enumerate() {
                let i: usize = id[1..].parse().unwrap();
                let (mine, orig) = (part.episode_range(e), data.episode_range(i));
                assert_eq!(mine.len(), orig.len());
                for (r, o) in mine.zip(orig) {
                    assert_eq!(part.action(r), data.action(o));
                    assert_eq!(part.symbols().unwrap()[r], data.symbols().unwrap()[o]);
                    let row = |d: &Dataset, r: usize| d.embeddings().unwrap().data[2 * r..2 * r + 2].to_vec();
                    assert_eq!(row(part, r), row(&data, o));
                }
            }
            let ids: Vec<usize> = part.episode_ids().iter().map(|id| id[1..].parse().unwrap()).collect();
            assert!(ids.windows(2).all(|w| w[0] < w[1]), "file order kept: {ids:?}");
        }
        let again = data.split_held_out(0.25, 7).unwrap();
        assert_eq!(again.1.episode_ids(), held.episode_ids(), "same seed, same split");
        assert_ne!(data.split_held_out(0.25, 8).unwrap().1.episode_ids(), held.episode_ids());
        // Tiny and huge fractions still leave both parts non-empty.
        assert_eq!(data.split_held_out(0.01, 0).unwrap().1.num_episodes(), 1);
        assert_eq!(data.split_held_out(0.99, 0).unwrap().0.num_episodes(), 1);
        assert!(data.split_held_out(1.0, 0).is_err());
        assert!(data.split_held_out(f64::NAN, 0).is_err());
        assert!(numbered(1).split_held_out(0.5, 0).is_err());
    }

    #[test]
    fn npy_unicode_strings_parse() {
        let header = "{'descr': '<U2', 'fortran_order': False, 'shape': (2,), }";
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        for s in ["c0", "d"] {
            let mut cs: Vec<u32> = s.chars().map(|c| c as u32).collect();
            cs.resize(2, 0);
            for c in cs {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        let a = read_npy(&b[..], b.len() as u64).unwrap();
        assert_eq!(a.strings().unwrap(), vec!["c0".to_string(), "d".to_string()]);
        let mut extra = b.clone();
        extra.push(0);
        assert!(read_npy(&extra[..], extra.len() as u64).err().unwrap().starts_with("extra data after the 16 bytes"));
        assert!(read_npy(&b[..b.len() - 1], u64::MAX).err().unwrap().starts_with("truncated data"));
        let mut v9 = b.clone();
        v9[6] = 9;
        assert_eq!(
            read_npy(&v9[..], v9.len() as u64).err().unwrap(),
            ".npy format version 9.0 is not supported (1.0, 2.0 and 3.0 are)"
        );
    }
}
