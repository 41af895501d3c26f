//! The shared test fixtures of the workspace, defined once: seeded data,
//! table builders and the golden tables, table images, and the ground side
//! of an upload over link frames. Every crate's tests use these; nothing
//! here is used outside tests.
//!
//! Fixtures panic on failure (a fixture that cannot be built is a broken
//! test). The cross-crate tests of the workspace live beside this library
//! (`tests/cross-crate/`).

use fsw_core::link::{Command, MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame, handle_frame};
use fsw_core::store::TableKey;
use tables::capacity::MAX_IMAGE_LEN;
use tables::{
    InputRole, InputSpec, LimitsTable, Measure, OutputSpec, SettleBoundaryTable, SurfaceModel,
    SurrogateTable, TableKind, TableMeta, TablePayload, TableScalar,
};

/// SplitMix64 (Steele, Lea & Flood 2014): a small, well-known generator for
/// reproducible test data.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform in [low, high) (the same as [`range`](Self::range)).
    pub fn between(&mut self, low: f64, high: f64) -> f64 {
        self.range(low, high)
    }

    /// A uniformly distributed unit vector.
    pub fn direction(&mut self) -> [f64; 3] {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let rho = (1.0 - z * z).sqrt();
        [rho * phi.cos(), rho * phi.sin(), z]
    }

    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
}

/// An empty scratch directory for one test: `<temp>/<prefix>-<pid>`,
/// emptied first.
pub fn scratch_dir(prefix: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{prefix}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// Run the program `binary` (a test's `env!("CARGO_BIN_EXE_…")`) with
/// `args`; its exit status and output.
pub fn run(binary: &str, args: &[&str]) -> std::process::Output {
    std::process::Command::new(binary)
        .args(args)
        .output()
        .expect("the program runs")
}

/// Run `binary` with `args` and the environment variables `env` added.
pub fn run_with_env(binary: &str, args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    std::process::Command::new(binary)
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("the program runs")
}

/// Define, in a test file of a crate with a binary, `fn $name(args)`
/// running that binary (`$binary` is its `CARGO_BIN_EXE_…` variable) and
/// `fn scratch(name)` giving an empty directory `<temp>/$prefix-name-<pid>`.
#[macro_export]
macro_rules! binary_test_helpers {
    ($name:ident, $binary:literal, $prefix:literal) => {
        /// Run the binary under test with `args`.
        fn $name(args: &[&str]) -> std::process::Output {
            $crate::run(env!($binary), args)
        }

        /// An empty scratch directory for one test.
        #[allow(dead_code)]
        fn scratch(name: &str) -> std::path::PathBuf {
            $crate::scratch_dir(&format!("{}-{name}", $prefix))
        }
    };
}

/// Every file of `files` exists in `dir` and is not empty.
pub fn assert_files(dir: &std::path::Path, files: &[&str]) {
    for file in files {
        let metadata = std::fs::metadata(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(metadata.len() > 0, "{file} is empty");
    }
}

/// The identity of the test tables: slot `table_id`, version 7, a fixed
/// creation time and the digest bytes 0, 1, …, 31.
pub fn meta(table_id: u16) -> TableMeta {
    TableMeta {
        table_id,
        table_version: 7,
        creation_time_s: 1_790_000_000,
        provenance_digest: core::array::from_fn(|i| i as u8),
    }
}

/// An input (unit "m"); see [`InputSpec::new`].
pub fn input<S>(name: &str, lo: S, hi: S, measure: Measure, role: InputRole) -> InputSpec<S> {
    InputSpec::new(name, "m", lo, hi, measure, role).expect("input name fits")
}

/// An output; see [`OutputSpec::new`].
pub fn output<S>(name: &str, unit: &str, error_bound: S) -> OutputSpec<S> {
    OutputSpec::new(name, unit, error_bound).expect("output name fits")
}

/// Directory of the golden images (`tables/data/golden`).
pub const GOLDEN_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tables/data/golden");

/// The small surrogate pinned by the golden image: 2 inputs, 2 outputs,
/// 4 terms.
pub fn golden_surrogate() -> SurrogateTable<f32> {
    let mut table = SurrogateTable::new(
        &[
            input("dv", -1.0, 3.0, Measure::Uniform, InputRole::Navigated),
            input(
                "cor",
                0.55,
                0.85,
                Measure::TruncatedGaussian { k_sigma: 3.0 },
                InputRole::Uncertain,
            ),
        ],
        &[output("land_x", "m", 0.5), output("v_land", "m/s", 0.001)],
        3,
    )
    .expect("golden surrogate");
    for (index, coefficients) in [
        ([0, 0], [10.0, 0.05]),
        ([1, 0], [2.5, -0.01]),
        ([0, 2], [-0.75, 0.002]),
        ([3, 1], [0.125, 1.0e-4]),
    ] {
        table.push_term(&index, &coefficients).expect("golden term");
    }
    table
}

/// The limits of the golden image, also the standard layout of the test
/// limits: outputs x, y, z, speed, angle = 0, 1, 2, 3, 4; the deployment
/// surrogate and the nominal-rocks boundary.
pub fn golden_limits() -> LimitsTable {
    LimitsTable {
        surrogate_id: 0,
        settle_boundary_id: 1,
        landing_position_outputs: [0, 1, 2],
        touchdown_speed_output: 3,
        impact_angle_output: 4,
        target_site_m: [0.0, 87.0, 0.0],
        max_miss_distance_m: 100.0,
        max_mean_touchdown_speed_m_s: 0.10,
        max_mean_impact_angle_deg: 25.0,
        max_footprint_3sigma_m: 150.0,
        min_settle_probability: 0.9,
        sample_count: 256,
    }
}

/// A nominal-rocks settle boundary (slot 1) with the given Chebyshev
/// coefficients (m/s) over [0°, 90°].
pub fn settle_boundary(coefficients_m_s: &[f32], error_bound_m_s: f32) -> SettleBoundaryTable {
    SettleBoundaryTable {
        surface_model: SurfaceModel::NominalRocks,
        impact_angle_lo_deg: 0.0,
        impact_angle_hi_deg: 90.0,
        coefficients_m_s: heapless::Vec::from_slice(coefficients_m_s).expect("coefficients fit"),
        error_bound_m_s,
    }
}

/// The settle boundary of the golden image.
pub fn golden_settle_boundary() -> SettleBoundaryTable {
    settle_boundary(&[0.06, -0.02, 0.004], 0.002)
}

/// All multi-indices of total degree ≤ `degree` in `d` inputs, in graded
/// lexicographic order.
pub fn total_degree_set(d: usize, degree: u8) -> Vec<Vec<u8>> {
    fn extend(prefix: &mut Vec<u8>, d: usize, budget: u8, out: &mut Vec<Vec<u8>>) {
        if prefix.len() == d {
            out.push(prefix.clone());
            return;
        }
        for k in 0..=budget {
            prefix.push(k);
            extend(prefix, d, budget - k, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    extend(&mut Vec::new(), d, degree, &mut out);
    out.sort_by_key(|index| index.iter().map(|&k| u32::from(k)).sum::<u32>());
    out
}

/// A random f64 surrogate: `d` inputs with random boxes and the given
/// measures (cycled), `m` outputs, the total-degree set of `degree`,
/// coefficients decaying like 1/(1 + |i|)².
pub fn random_surrogate(
    rng: &mut SplitMix64,
    d: usize,
    m: usize,
    degree: u8,
    measures: &[Measure],
) -> SurrogateTable<f64> {
    let inputs: Vec<_> = (0..d)
        .map(|k| {
            let lo = rng.range(-100.0, 100.0);
            let width = rng.range(0.01, 50.0);
            input(
                "x",
                lo,
                lo + width,
                measures[k % measures.len()],
                InputRole::Uncertain,
            )
        })
        .collect();
    let outputs: Vec<_> = (0..m).map(|_| output("y", "m", 0.0)).collect();
    let mut table = SurrogateTable::new(&inputs, &outputs, degree).expect("random surrogate");
    for index in total_degree_set(d, degree) {
        let order: f64 = index.iter().map(|&k| f64::from(k)).sum();
        let coefficients: Vec<f64> = (0..m)
            .map(|_| rng.range(-1.0, 1.0) / (1.0 + order).powi(2))
            .collect();
        table.push_term(&index, &coefficients).expect("term fits");
    }
    table
}

/// The same surrogate rounded to f32.
pub fn to_f32(table: &SurrogateTable<f64>) -> SurrogateTable<f32> {
    let inputs: Vec<_> = table
        .inputs
        .iter()
        .map(|i| i.map_scalar(|v| v as f32))
        .collect();
    let outputs: Vec<_> = table
        .outputs
        .iter()
        .map(|o| o.map_scalar(|v| v as f32))
        .collect();
    let mut out = SurrogateTable::new(&inputs, &outputs, table.max_degree).expect("f32 table");
    for t in 0..usize::from(table.n_terms) {
        let c: Vec<f32> = table
            .term_coefficients(t)
            .expect("term")
            .iter()
            .map(|&c| c as f32)
            .collect();
        out.push_term(table.multi_index(t).expect("term"), &c)
            .expect("term fits");
    }
    out
}

/// The naive reference evaluator: T_k(t) = cos(k·arccos t), t mapped as
/// (2x − lo − hi)/(hi − lo), summed term by term in f64 (independent of the
/// flight evaluator's recurrence and summation).
pub fn naive_evaluate<S: TableScalar + Into<f64>>(
    table: &SurrogateTable<S>,
    x: &[f64],
) -> Vec<f64> {
    let m = usize::from(table.n_outputs);
    let t: Vec<f64> = table
        .inputs
        .iter()
        .zip(x)
        .map(|(spec, &x)| {
            let (lo, hi) = (spec.lo.into(), spec.hi.into());
            ((2.0 * x - lo - hi) / (hi - lo)).clamp(-1.0, 1.0)
        })
        .collect();
    let mut out = vec![0.0; m];
    for term in 0..usize::from(table.n_terms) {
        let index = table.multi_index(term).expect("term");
        let basis: f64 = index
            .iter()
            .zip(&t)
            .map(|(&n, &tk)| (f64::from(n) * tk.acos()).cos())
            .product();
        for (o, &c) in out
            .iter_mut()
            .zip(table.term_coefficients(term).expect("term"))
        {
            *o += c.into() * basis;
        }
    }
    out
}

/// A random point inside the surrogate's box (corners included with
/// probability 1/4 per coordinate).
pub fn random_point<S: Copy + Into<f64>>(
    rng: &mut SplitMix64,
    table: &SurrogateTable<S>,
) -> Vec<f64> {
    table
        .inputs
        .iter()
        .map(|spec| {
            let (lo, hi) = (spec.lo.into(), spec.hi.into());
            match rng.below(8) {
                0 => lo,
                1 => hi,
                _ => rng.range(lo, hi),
            }
        })
        .collect()
}

/// The image of `table` in slot `table_id` (with [`meta`]).
pub fn image<T: TablePayload>(table: &T, table_id: u16) -> Vec<u8> {
    image_with(&meta(table_id), table)
}

/// The image of `table` with the identity `meta`.
pub fn image_with<T: TablePayload>(meta: &TableMeta, table: &T) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_IMAGE_LEN];
    let len = tables::encode(meta, table, &mut buf).expect("valid table");
    buf.truncate(len);
    buf
}

/// Rewrite the CRC trailer of an image so that a deliberately altered image
/// passes the framing checks and reaches the validator.
pub fn fix_crc(image: &mut [u8]) {
    let at = image.len() - 4;
    let crc = tables::crc32(&image[..at]);
    image[at..].copy_from_slice(&crc.to_le_bytes());
}

/// A well-framed image (header with [`meta`]`(0)`, CRC) around the postcard
/// encoding of `payload`, bypassing `encode`'s validation: for tests that
/// `decode` refuses invalid content.
pub fn raw_image<T: serde::Serialize>(kind: TableKind, payload: &T) -> Vec<u8> {
    raw_image_of_bytes(
        kind,
        &postcard::to_allocvec(payload).expect("payload serialises"),
    )
}

/// A well-framed image around the payload bytes `payload`.
pub fn raw_image_of_bytes(kind: TableKind, payload: &[u8]) -> Vec<u8> {
    let header = tables::TableHeader {
        kind,
        meta: meta(0),
        payload_len: payload.len() as u32,
    };
    let mut image = header.to_bytes().to_vec();
    image.extend_from_slice(payload);
    image.extend_from_slice(&[0; 4]);
    fix_crc(&mut image);
    image
}

/// Check that the image of `table` in slot `table_id` equals the golden
/// image `name` and decodes back to `table`. With the environment variable
/// `TABLES_BLESS_GOLDEN` set, (re)write the golden image first.
pub fn check_golden<T: TablePayload + PartialEq + core::fmt::Debug>(
    name: &str,
    table_id: u16,
    table: &T,
) {
    let path = format!("{GOLDEN_DIR}/{name}");
    let image = image(table, table_id);
    if std::env::var_os("TABLES_BLESS_GOLDEN").is_some() {
        std::fs::write(&path, &image).expect("golden image written");
    }
    let golden = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(
        image, golden,
        "the encoding of {name} changed: if intended, bump FORMAT_VERSION and re-bless \
         with TABLES_BLESS_GOLDEN=1 cargo test -p tables --test codec golden"
    );
    let (header, decoded) = tables::decode::<T>(&golden).expect("golden image decodes");
    assert_eq!(&decoded, table);
    assert_eq!(header.meta, meta(table_id));
}

/// The store of the tests: over storage in host memory.
pub type Store = fsw_core::HostStore;

/// An empty store over a new (erased) storage.
pub fn store() -> Store {
    fsw_core::host_store()
}

/// The frame of `message`.
pub fn frame<T: serde::Serialize>(message: &T) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_FRAME_LEN];
    let len = encode_frame(message, &mut buf).expect("message fits a frame");
    buf.truncate(len);
    buf
}

/// A frame of `message` built by hand: COBS(version ‖ postcard ‖ CRC-32)
/// ‖ 0, with none of `encode_frame`'s limits (for tests of what the link
/// refuses).
pub fn unchecked_frame<T: serde::Serialize>(message: &T) -> Vec<u8> {
    frame_of_body(&postcard::to_allocvec(message).expect("message serialises"))
}

/// A frame around the message bytes `message` built by hand, written
/// from the ICD (tables/README.md, Uplink frames): the version byte
/// [`fsw_core::link::LINK_VERSION`], the bytes, the CRC-32 of both
/// little-endian, COBS, the terminating zero.
pub fn frame_of_body(message: &[u8]) -> Vec<u8> {
    let mut raw = vec![fsw_core::link::LINK_VERSION];
    raw.extend_from_slice(message);
    let crc = tables::crc32(&raw);
    raw.extend_from_slice(&crc.to_le_bytes());
    let mut frame = cobs::encode_vec(&raw);
    frame.push(0);
    frame
}

/// Send `command` to `store` as a frame; the reply frame.
pub fn exchange(store: &mut Store, command: &Command<'_>) -> Vec<u8> {
    let mut request = frame(command);
    let mut reply = vec![0u8; MAX_FRAME_LEN];
    let mut workspace = Box::new(fsw_core::DecisionWorkspace::new());
    let len = handle_frame(store, &mut workspace, &mut request, &mut reply).expect("reply fits");
    reply.truncate(len);
    reply
}

/// Upload `image` into slot `key` over frames (the ground side of an
/// upload: [`fsw_core::link::upload_commands`], `chunk_len` bytes a chunk);
/// the first reply that is not an acknowledgement, if any.
pub fn upload(
    store: &mut Store,
    key: TableKey,
    image: &[u8],
    chunk_len: usize,
) -> Result<(), String> {
    for command in fsw_core::link::upload_commands(key, image, chunk_len) {
        let mut reply = exchange(store, &command);
        let telemetry: Telemetry<'_> = decode_frame(&mut reply).expect("reply decodes");
        if !matches!(telemetry, Telemetry::Ack | Telemetry::Committed(_)) {
            return Err(format!("{command:?} → {telemetry:?}"));
        }
    }
    Ok(())
}

/// Upload `image` into slot `key` by calling the store directly with the
/// same command sequence ([`fsw_core::link::upload_commands`], `chunk_len`
/// bytes a chunk); the first refusal, if any.
pub fn upload_direct(
    store: &mut Store,
    key: TableKey,
    image: &[u8],
    chunk_len: usize,
) -> Result<(), fsw_core::UplinkError> {
    let mut dump = [0u8; fsw_core::link::MAX_CHUNK_LEN];
    let mut workspace = Box::new(fsw_core::DecisionWorkspace::new());
    for command in fsw_core::link::upload_commands(key, image, chunk_len) {
        match fsw_core::link::handle_command(store, &mut workspace, &command, &mut dump) {
            Telemetry::Ack | Telemetry::Committed(_) => {}
            Telemetry::Nak(error) => return Err(error),
            other => panic!("{command:?} answered {other:?}"),
        }
    }
    Ok(())
}

/// The whole active image of slot `key`, dumped in 37-byte pieces; `None`
/// if the slot has no active table.
pub fn dump_all(store: &Store, key: TableKey) -> Option<Vec<u8>> {
    let mut image = Vec::new();
    let mut buf = [0u8; 37];
    loop {
        match store.dump(key, image.len() as u32, &mut buf) {
            Ok(chunk) => {
                image.extend_from_slice(&buf[..chunk.len as usize]);
                if image.len() as u32 == chunk.total {
                    return Some(image);
                }
            }
            Err(fsw_core::UplinkError::NoActiveTable) => return None,
            Err(other) => panic!("dump failed: {other:?}"),
        }
    }
}

/// The image of a small surrogate (1 navigated and 1 uncertain input, 5
/// terms of degree 4, coefficients `scale / (n + 1)`) in slot `table_id`
/// at `version`.
pub fn small_surrogate_image(table_id: u16, version: u32, scale: f32) -> Vec<u8> {
    let mut table = SurrogateTable::new(
        &[
            input("x", 0.0f32, 1.0, Measure::Uniform, InputRole::Navigated),
            input("x", 0.55, 0.85, Measure::Uniform, InputRole::Uncertain),
        ],
        &[output("y", "m", 0.1f32)],
        4,
    )
    .expect("small surrogate");
    for n in 0..5u8 {
        table
            .push_term(&[n, 4 - n], &[scale / f32::from(n + 1)])
            .expect("term fits");
    }
    let meta = TableMeta {
        table_id,
        table_version: version,
        creation_time_s: 1_800_000_000,
        provenance_digest: [version as u8; 32],
    };
    image_with(&meta, &table)
}

/// Inputs: "dv" navigated on [−1, 1]; "cor" uncertain, uniform on [−1, 1]
/// (so mapped t = physical value). Outputs:
///   x = 10 + 5 t_dv + 2 t_cor, y = 87, z = 0,
///   speed = 0.05 + 0.01 t_cor (m/s), angle = 10 + 5 t_dv (deg).
/// Conditioned on t_dv: E[x] = 10 + 5 t_dv, Var x = 4/3 (footprint
/// 3·√(4/3)); speed uniform on [0.04, 0.06].
pub fn linear_decision_surrogate(
    position_error_m: f32,
    speed_error: f32,
    angle_error: f32,
) -> SurrogateTable<f32> {
    let mut table = SurrogateTable::new(
        &[
            input("x", -1.0f32, 1.0, Measure::Uniform, InputRole::Navigated),
            input("x", -1.0f32, 1.0, Measure::Uniform, InputRole::Uncertain),
        ],
        &[
            output("land_x", "m", position_error_m),
            output("land_y", "m", 0.0),
            output("land_z", "m", 0.0),
            output("v_land", "m/s", speed_error),
            output("theta_land", "deg", angle_error),
        ],
        1,
    )
    .expect("decision surrogate");
    table
        .push_term(&[0, 0], &[10.0, 87.0, 0.0, 0.05, 10.0])
        .expect("decision surrogate");
    table
        .push_term(&[1, 0], &[5.0, 0.0, 0.0, 0.0, 5.0])
        .expect("decision surrogate");
    table
        .push_term(&[0, 1], &[2.0, 0.0, 0.0, 0.01, 0.0])
        .expect("decision surrogate");
    table
}

/// The limits of the decision tests on [`linear_decision_surrogate`]: the
/// [`golden_limits`] layout with the target at (10, 87, 0) m, a 50 m
/// footprint, a settle probability of 0.5 over 1,024 samples.
pub fn decision_limits() -> LimitsTable {
    LimitsTable {
        target_site_m: [10.0, 87.0, 0.0],
        max_footprint_3sigma_m: 50.0,
        min_settle_probability: 0.5,
        sample_count: 1024,
        ..golden_limits()
    }
}

/// A nominal-rocks settle boundary v_max = `v_max_m_s` at every angle in
/// [0°, 90°], with no error.
pub fn flat_settle_boundary(v_max_m_s: f32) -> SettleBoundaryTable {
    settle_boundary(&[v_max_m_s], 0.0)
}

/// Upload `table` into slot `table_id` of its kind and make it active.
pub fn install<T: TablePayload>(store: &mut Store, table_id: u16, table: &T) {
    let key = TableKey {
        kind: T::KIND,
        table_id,
    };
    upload(store, key, &image(table, table_id), 0).expect("upload");
}

/// The key of slot `table_id` of `kind`.
pub fn key(kind: TableKind, table_id: u16) -> TableKey {
    TableKey { kind, table_id }
}

/// proptest strategies of table contents.
pub mod strategies {
    use super::{input, output};
    use proptest::prelude::*;
    use tables::{InputRole, Measure, SurrogateTable};

    /// Any input measure, truncated Gaussians with k in [0.5, 6).
    pub fn arb_measure() -> impl Strategy<Value = Measure> {
        prop_oneof![
            Just(Measure::Uniform),
            Just(Measure::Arcsine),
            (0.5f32..6.0).prop_map(|k_sigma| Measure::TruncatedGaussian { k_sigma }),
        ]
    }

    prop_compose! {
        /// A random valid f32 surrogate: 1–6 inputs with random boxes and
        /// measures, 1–4 outputs, degree ≤ 8, up to 40 distinct terms.
        pub fn arb_surrogate()(
            d in 1usize..=6,
            m in 1usize..=4,
            degree in 0u8..=8,
            terms in 1usize..=40,
            seed in any::<u64>(),
            measures in proptest::collection::vec(arb_measure(), 6),
            boxes in proptest::collection::vec((-1.0e3f32..1.0e3, 1.0e-3f32..1.0e3), 6),
        ) -> SurrogateTable<f32> {
            let inputs: Vec<_> = (0..d).map(|k| {
                let (lo, width) = boxes[k];
                input("x", lo, lo + width, measures[k], InputRole::Uncertain)
            }).collect();
            let outputs: Vec<_> = (0..m).map(|_| output("y", "m", 0.01)).collect();
            let mut table = SurrogateTable::new(&inputs, &outputs, degree).unwrap();
            let mut state = seed | 1;
            let mut seen = std::collections::HashSet::new();
            for _ in 0..terms {
                let index: Vec<u8> = (0..d).map(|_| {
                    state ^= state << 13; state ^= state >> 7; state ^= state << 17;
                    (state % (u64::from(degree) + 1)) as u8
                }).collect();
                if seen.insert(index.clone()) {
                    let coefficients: Vec<f32> = (0..m).map(|o| (state >> (8 * o)) as u16 as f32 / 977.0 - 30.0).collect();
                    table.push_term(&index, &coefficients).unwrap();
                }
            }
            table
        }
    }
}

/// Independent references for the moment tests: Gauss rules, dense
/// quasi-Monte Carlo sampling, and a one-input series.
pub mod reference {
    use super::{input, output};
    use fsw_core::SurrogateView;
    use fsw_core::measure::inverse_cdf;
    use fsw_core::sobol::Sobol;
    use tables::{InputRole, Measure, SurrogateTable};

    /// A one-input series y = Σ c_n T_n(x), x on [−2, 4] with `measure`.
    pub fn one_input_series(measure: Measure, coefficients: &[f64]) -> SurrogateTable<f64> {
        let mut table = SurrogateTable::new(
            &[input("x", -2.0, 4.0, measure, InputRole::Uncertain)],
            &[output("y", "m", 0.0)],
            (coefficients.len() - 1) as u8,
        )
        .unwrap();
        for (n, &c) in coefficients.iter().enumerate() {
            table.push_term(&[n as u8], &[c]).unwrap();
        }
        table
    }

    /// Gauss–Legendre (uniform) or Gauss–Chebyshev (arcsine) nodes and
    /// probability weights with `n` points: exact for degree ≤ 2n − 1.
    pub fn gauss_rule(measure: Measure, n: usize) -> Vec<(f64, f64)> {
        match measure {
            Measure::Arcsine => (1..=n)
                .map(|j| {
                    (
                        ((2 * j - 1) as f64 * std::f64::consts::PI / (2 * n) as f64).cos(),
                        1.0 / n as f64,
                    )
                })
                .collect(),
            Measure::Uniform => {
                // Golub–Welsch would need an eigen-solver; Newton on P_n is enough.
                (0..n)
                    .map(|i| {
                        let mut x =
                            (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
                        let mut dp = 1.0;
                        for _ in 0..100 {
                            let (mut p0, mut p1) = (1.0, x);
                            for k in 2..=n {
                                let k = k as f64;
                                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                                p0 = p1;
                                p1 = p2;
                            }
                            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                            x -= p1 / dp;
                        }
                        (x, 1.0 / ((1.0 - x * x) * dp * dp))
                    })
                    .collect()
            }
            Measure::TruncatedGaussian { .. } => unreachable!(),
        }
    }

    /// Mean and covariance of the surrogate by pushing `samples` Sobol points
    /// through it with each input's inverse CDF (inputs in `fixed` held).
    pub fn sampled_moments(
        view: &SurrogateView<'_, f64>,
        fixed: &[Option<f64>],
        samples: u32,
    ) -> (Vec<f64>, Vec<Vec<f64>>) {
        let d = view.n_inputs();
        let m = view.n_outputs();
        let sobol = Sobol::new();
        let mut sum = vec![0.0; m];
        let mut sum2 = vec![vec![0.0; m]; m];
        let mut out = vec![0.0; m];
        for n in 0..samples {
            let mut dim = 0;
            let t: Vec<f64> = (0..d)
                .map(|k| match fixed[k] {
                    Some(x) => view.map_input(k, x).unwrap(),
                    None => {
                        let u = sobol.point::<f64>(n, dim).unwrap();
                        dim += 1;
                        inverse_cdf(view.inputs()[k].measure, u)
                    }
                })
                .collect();
            view.evaluate_unit(&t, &mut out).unwrap();
            for a in 0..m {
                sum[a] += out[a];
                for b in 0..m {
                    sum2[a][b] += out[a] * out[b];
                }
            }
        }
        let n = f64::from(samples);
        let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
        let covariance = (0..m)
            .map(|a| (0..m).map(|b| sum2[a][b] / n - mean[a] * mean[b]).collect())
            .collect();
        (mean, covariance)
    }
}

/// Runs `binary` with `args` and a fixed `SOURCE_DATE_EPOCH`; its stdout,
/// or a panic with its stderr if it fails.
pub fn run_ok(binary: &str, args: &[&str]) -> String {
    let output = run_with_env(binary, args, &[("SOURCE_DATE_EPOCH", "1790000000")]);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// A small point design by `ground` (braking within 1.5 h, lead at most
/// 0.5 h) in `dir`; its design file.
pub fn small_point_design(ground: &str, dir: &std::path::Path) -> std::path::PathBuf {
    run_ok(
        ground,
        &[
            "design",
            "point",
            "--max-braking-time-h",
            "1.5",
            "--max-braking-lead-h",
            "0.5",
            "--quiet",
            "--out",
            dir.to_str().expect("a UTF-8 path"),
        ],
    );
    dir.join("design.json")
}

/// A coarse γ̃ map by `ground` (3 speeds × 3 angles, level 1, one check
/// cell) in `dir`, with `extra` arguments.
pub fn small_gamma_map(ground: &str, dir: &std::path::Path, extra: &[&str]) {
    let mut args = vec![
        "gamma-map",
        "--speed-min-cm-s",
        "2",
        "--speed-max-cm-s",
        "10",
        "--speed-step-cm-s",
        "4",
        "--angle-max-deg",
        "60",
        "--angle-step-deg",
        "30",
        "--level",
        "1",
        "--check-cells",
        "2:0",
        "--check-samples",
        "4",
        "--quiet",
        "--out",
        dir.to_str().expect("a UTF-8 path"),
    ];
    args.extend_from_slice(extra);
    run_ok(ground, &args);
}

/// Waits (up to two minutes) until the file `file` has at least `lines`
/// lines while `child` runs; panics if the child ends first.
pub fn wait_for_lines(child: &mut std::process::Child, file: &std::path::Path, lines: usize) {
    let count = || {
        std::fs::read_to_string(file)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let started = std::time::Instant::now();
    while count() < lines {
        assert!(
            child.try_wait().expect("the child's status").is_none(),
            "the run ended before it could be interrupted"
        );
        assert!(
            started.elapsed().as_secs() < 120,
            "no {lines} lines in {} after 120 s",
            file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}
