//! Arguments shared by several commands.

use super::CliError;
use ground_harness::contact::{ContactParameters, RockModel};
use ground_harness::propagation::{LandingCondition, Propagator, scenario_contact_parameters};
use ground_harness::scenario::Scenario;
use ground_harness::valid_range::{ValidRange, format_number};

/// The valid interval of every numeric flag (the library's, so that the
/// command line and the library check the same ranges).
pub use ground_harness::valid_range::inputs as ranges;

/// `value` if it lies in `range`, else an error naming `flag`, the value
/// and the interval.
pub fn check_flag(flag: &str, value: f64, range: ValidRange) -> Result<f64, CliError> {
    range.check(value).map_err(|expected| {
        CliError::Argument(format!("{flag} {}: {expected}", format_number(value)))
    })
}

/// A flag error: `FLAG VALUE: expected …`, numbers written compactly
/// (`1e-300`, not three hundred digits).
pub fn argument(flag: &str, value: impl FlagValue, expected: &str) -> CliError {
    CliError::Argument(format!("{flag} {}: expected {expected}", value.flag_text()))
}

/// A flag's value as an error message shows it.
pub trait FlagValue {
    /// The value's text.
    fn flag_text(&self) -> String;
}

impl FlagValue for f64 {
    fn flag_text(&self) -> String {
        format_number(*self)
    }
}

macro_rules! flag_value_as_displayed {
    ($($t:ty),*) => {$(
        impl FlagValue for $t {
            fn flag_text(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
flag_value_as_displayed!(u16, u32, u64, usize, i32, i64, &str, String, &String);

/// Stack of each worker thread: the table builders hold fixed-capacity
/// flight tables by value (a full surrogate table is ~120 KB in f64), and
/// an unoptimised build copies them several times; rayon's default (the
/// platform's 2 MiB) overflowed in a debug build of `tables build`.
pub const WORKER_STACK_BYTES: usize = 32 << 20;

/// How many threads `--threads` may ask for: four per hardware thread.
pub fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, usize::from)
}

/// The worker pool for `--threads` (`None`: one thread per core). Refuses
/// 0 and more than [`max_threads`].
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    let threads = match threads {
        None => 0,
        Some(n) if (1..=max_threads()).contains(&n) => n,
        Some(n) => {
            return Err(argument(
                "--threads",
                n,
                &format!(
                    "at least 1 thread and at most {} (4 per hardware thread)",
                    max_threads()
                ),
            ));
        }
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(WORKER_STACK_BYTES)
        .build()
        .map_err(|e| CliError::Other(format!("--threads {threads}: {e}")))
}

/// Rock model selection on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RocksArg {
    /// Smooth surface: restitution only.
    Off,
    /// Nominal boulders (b/a = 0.7, c/a = 0.44).
    Nominal,
    /// Flat boulders (b/a = 0.9, c/a = 0.2).
    Flat,
}

/// Surface contact overrides.
#[derive(Debug, Clone, clap::Args)]
pub struct ContactArgs {
    /// Coefficient of restitution ε in [0, 1] (default: the scenario's
    /// nominal value).
    #[arg(long)]
    pub restitution: Option<f64>,
    /// Rock model (default: the scenario's).
    #[arg(long, value_enum)]
    pub rocks: Option<RocksArg>,
}

impl ContactArgs {
    /// The contact parameters: the scenario's, with these overrides.
    pub fn parameters(&self, scenario: &Scenario) -> Result<ContactParameters, CliError> {
        let mut parameters = scenario_contact_parameters(scenario);
        if let Some(restitution) = self.restitution {
            parameters.restitution = check_flag("--restitution", restitution, ranges::RESTITUTION)?;
        }
        if let Some(rocks) = self.rocks {
            let tilts = &scenario.surface.rock_tilt;
            parameters.rocks = match rocks {
                RocksArg::Off => None,
                RocksArg::Nominal => Some(RockModel {
                    alpha: tilts.nominal.alpha,
                    beta: tilts.nominal.beta,
                }),
                RocksArg::Flat => Some(RockModel {
                    alpha: tilts.flat.alpha,
                    beta: tilts.flat.beta,
                }),
            };
        }
        Ok(parameters)
    }
}

/// A touchdown on Dimorphos (SI); defaults: the DART crater, 5 cm/s, 20°.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct LandingArgs {
    /// Site latitude, Dimorphos body frame (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub latitude_deg: f64,
    /// Site longitude (deg; 0° faces away from Didymos, 90° = DART crater).
    #[arg(long, default_value_t = 90.0, allow_negative_numbers = true)]
    pub longitude_deg: f64,
    /// Touchdown speed relative to Dimorphos (cm/s).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub speed_cm_s: f64,
    /// Impact angle from the normal, [0°, 90°).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub impact_angle_deg: f64,
    /// Azimuth of the tangential velocity from the projected −x axis,
    /// counter-clockwise about the normal (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub azimuth_deg: f64,
}

impl LandingArgs {
    /// As a landing condition, each value checked against its flag's range.
    pub fn condition(&self) -> Result<LandingCondition, CliError> {
        Ok(LandingCondition {
            latitude_deg: check_flag("--latitude-deg", self.latitude_deg, ranges::LATITUDE_DEG)?,
            longitude_deg: check_flag("--longitude-deg", self.longitude_deg, ranges::ANGLE_DEG)?,
            speed_m_s: check_flag(
                "--speed-cm-s",
                self.speed_cm_s,
                ranges::TOUCHDOWN_SPEED_CM_S,
            )? * 1e-2,
            impact_angle_deg: check_flag(
                "--impact-angle-deg",
                self.impact_angle_deg,
                ranges::IMPACT_ANGLE_DEG,
            )?,
            azimuth_deg: check_flag("--azimuth-deg", self.azimuth_deg, ranges::ANGLE_DEG)?,
        })
    }
}

/// A checked `--state`: positions (m) and velocities (m/s) in their ranges.
pub fn check_state(state: [f64; 6]) -> Result<[f64; 6], CliError> {
    for (k, &value) in state.iter().enumerate() {
        let range = if k < 3 {
            ranges::STATE_POSITION_M
        } else {
            ranges::STATE_VELOCITY_M_S
        };
        let component = ["x", "y", "z", "vx", "vy", "vz"][k];
        check_flag(&format!("--state ({component})"), value, range)?;
    }
    Ok(state)
}

/// A synodic start state on the command line: `--state x,y,z,vx,vy,vz`
/// in m and m/s from the barycentre (x towards Dimorphos, z along the
/// orbit normal), six comma-separated numbers (clap splits and counts them).
#[derive(Debug, Clone, clap::Args)]
pub struct StateArg {
    /// Start from this synodic state instead of a landing condition:
    /// x,y,z,vx,vy,vz in m and m/s from the barycentre (x towards
    /// Dimorphos, z along the orbit normal).
    #[arg(
        long = "state",
        value_name = "X,Y,Z,VX,VY,VZ",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub values: Option<Vec<f64>>,
}

impl StateArg {
    /// The state, if given, each component checked against its range.
    pub fn state(&self) -> Result<Option<[f64; 6]>, CliError> {
        let Some(values) = &self.values else {
            return Ok(None);
        };
        let state = <[f64; 6]>::try_from(values.as_slice()).map_err(|_| {
            CliError::Argument(format!(
                "--state: {} value(s) given, expected 6 comma-separated numbers x,y,z,vx,vy,vz (m, m/s)",
                values.len()
            ))
        })?;
        check_state(state).map(Some)
    }
}

/// A propagator for the scenario with the contact overrides.
pub fn propagator(scenario: &Scenario, contact: &ContactArgs) -> Result<Propagator, CliError> {
    let base = Propagator::from_scenario(scenario)?;
    Ok(base.with_contact(contact.parameters(scenario)?)?)
}

/// A progress bar on stderr (hidden with `quiet` or when stderr is not a
/// terminal): elapsed time, bar, count, `message`, ETA.
pub fn progress_bar(
    quiet: bool,
    length: u64,
    message: impl Into<std::borrow::Cow<'static, str>>,
) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(length);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{wide_bar}] {pos}/{len} {msg}  ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message);
    bar
}
