//! The one key table: every key of the macro input and of a configuration
//! file, with the type of its value, its default, a one-line doc, the roles
//! that read it and the front ends that read it. The macro validator and
//! the configuration reader take their known keys, their suggestions and
//! their key lists from here, and the key reference of the facade crate's
//! documentation is checked against it.

use alloc::vec::Vec;
use core::fmt;

use super::options::{
    FORWARD_MODEL_NAMES, INPUT_KIND_NAMES, INTEGRATOR_NAMES, PLANT_INTEGRATION_NAMES, ROLE_NAMES, SCALAR_NAMES,
    STENCIL_NAMES, UPDATE_FORM_NAMES,
};

/// What a key's value is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// A table of further keys (`{ .. }` in the macro, `[table]` in TOML).
    Table,
    /// A list of tables (`[[table]]` or `[{ .. }, ..]` in TOML).
    Tables,
    /// Rows of exact numbers, `[[-1, 0], [0, -2]]`.
    Matrix,
    /// A list of exact numbers, one per channel.
    Numbers,
    /// One exact number.
    Number,
    /// A whole number ≥ 0.
    WholeNumber,
    /// One of these names.
    Keyword(&'static [&'static str]),
    /// A Rust path (`::activeinf`).
    Path,
    /// A file name, relative to the configuration file.
    File,
}

impl fmt::Display for ValueKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueKind::Table => f.write_str("table"),
            ValueKind::Tables => f.write_str("list of tables"),
            ValueKind::Matrix => f.write_str("matrix"),
            ValueKind::Numbers => f.write_str("list of numbers"),
            ValueKind::Number => f.write_str("number"),
            ValueKind::WholeNumber => f.write_str("whole number"),
            ValueKind::Path => f.write_str("path"),
            ValueKind::File => f.write_str("file name"),
            ValueKind::Keyword(names) => {
                for (i, name) in names.iter().enumerate() {
                    f.write_str(if i == 0 { "" } else { " or " })?;
                    write!(f, "`{name}`")?;
                }
                Ok(())
            }
        }
    }
}

/// Whether a key must be given, and what holds when it is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// The key must be given.
    Required,
    /// The key may be left out; then what it describes is absent.
    Optional,
    /// The key may be left out; then this holds.
    Default(&'static str),
}

impl fmt::Display for Presence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Presence::Required => f.write_str("required"),
            Presence::Optional => f.write_str("optional"),
            Presence::Default(value) => f.write_str(value),
        }
    }
}

/// Which roles (`role`) read a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Roles {
    /// Controllers and observers.
    Both,
    /// Controllers only; an observer refuses the key for this reason
    /// (empty for a key of a configuration file's closed loop, whose
    /// reason the configuration reader gives).
    Controller(&'static str),
    /// Observers only.
    Observer,
    /// A key of a configuration file's closed loop (the simulated plant,
    /// its noise, the run): an observer run on recorded data refuses it
    /// for this reason.
    Loop(&'static str),
}

/// Which front ends read a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrontEnds {
    /// The `activeinf!` macro and configuration files.
    Both,
    /// The `activeinf!` macro only.
    Macro,
    /// Configuration files only.
    Config,
}

/// A front end that reads keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrontEnd {
    /// The `activeinf!` macro.
    Macro,
    /// A configuration file.
    Config,
}

/// One key of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The dotted path: `sample_time`, `plant.A`, `faults.bursts.start`.
    pub path: &'static str,
    /// What its value is.
    pub value: ValueKind,
    /// Whether it must be given, and its default.
    pub presence: Presence,
    /// What it means, in one line.
    pub doc: &'static str,
    /// The roles that read it.
    pub roles: Roles,
    /// The front ends that read it.
    pub front_ends: FrontEnds,
    /// What a configuration file that leaves the key out gets (table 5.1),
    /// if anything: every key of a configuration file is optional.
    pub config_default: Option<&'static str>,
}

impl Key {
    /// Whether `front_end` reads this key.
    pub fn read_by(&self, front_end: FrontEnd) -> bool {
        matches!(
            (self.front_ends, front_end),
            (FrontEnds::Both, _) | (FrontEnds::Macro, FrontEnd::Macro) | (FrontEnds::Config, FrontEnd::Config)
        )
    }

    /// The table the key is in (`""` at the top level) and its own name.
    pub fn split(&self) -> (&'static str, &'static str) {
        self.path.rsplit_once('.').unwrap_or(("", self.path))
    }

    /// Why an observer run on recorded data refuses this key of a
    /// configuration file's closed loop, if it is one.
    pub fn loop_reason(&self) -> Option<&'static str> {
        match self.roles {
            Roles::Loop(why) => Some(why),
            _ => None,
        }
    }

    /// Why an observer refuses the key, if it does.
    pub fn not_for_observer(&self) -> Option<&'static str> {
        match self.roles {
            Roles::Controller(why) => Some(why),
            _ => None,
        }
    }
}

const fn key(
    path: &'static str,
    value: ValueKind,
    presence: Presence,
    roles: Roles,
    front_ends: FrontEnds,
    doc: &'static str,
) -> Key {
    Key { path, value, presence, doc, roles, front_ends, config_default: None }
}

impl Key {
    /// The key with the value a configuration file gets without it.
    const fn or_in_config(self, default: &'static str) -> Key {
        Key { config_default: Some(default), ..self }
    }
}

use FrontEnds::{Both as Each, Config, Macro};
use Presence::{Default, Optional, Required};
use Roles::{Both, Controller, Loop, Observer};
use ValueKind::*;

const LOOP: &str = "applies to a controller's loop";
const NO_SET_POINT: &str = "an observer has no set point: it estimates the state, it does not steer it";
const START: &str = "the plant's start is in the recorded data; the estimate starts from x̂ = 0";
const OWN_NOISE: &str =
    "the data carry their own noise; the seed of the Kalman filters' tuning record is `tuning_seed`";
const F64_OBSERVER: &str = "a generated observer computes in f64 only";

/// Every key, the macro's in the order its messages list them.
pub const KEYS: &[Key] = &[
    key(
        "scenario",
        WholeNumber,
        Default("0"),
        Loop(LOOP),
        Config,
        "the thesis's scenario: 0 on-line, 1 generalised plant with extra noise samples, 2 without, 3 as 2 with \
        growing order",
    )
    .or_in_config("`0`"),
    key("plant", Table, Required, Both, Each, "the plant x' = Ax + Bu + w, y = Cx + Du + z")
        .or_in_config("table 5.1's"),
    key("plant.A", Matrix, Required, Both, Each, "the state matrix, n × n").or_in_config("`[[-1]]`"),
    key("plant.B", Matrix, Required, Both, Each, "the input matrix, n × l").or_in_config("`[[1]]`"),
    key("plant.C", Matrix, Required, Both, Each, "the output matrix, q × n").or_in_config("`[[1]]`"),
    key(
        "plant.D",
        Matrix,
        Optional,
        Controller("an observer of a plant with feedthrough is not supported"),
        Each,
        "the feedthrough, q × l",
    ),
    key("set_point", Numbers, Required, Loop(NO_SET_POINT), Config, "the set point x_ref, one value per state")
        .or_in_config("`[2]`"),
    key("initial_state", Numbers, Default("zero"), Loop(START), Config, "the plant's state at t = 0")
        .or_in_config("zeros"),
    key("initial_input", Numbers, Default("zero"), Loop(START), Config, "the agent's action ũ⁽⁰⁾ at t = 0")
        .or_in_config("zeros"),
    key("embedding_order", WholeNumber, Required, Both, Each, "the embedding order p, at most 12").or_in_config("`3`"),
    key(
        "accuracy",
        WholeNumber,
        Default("1"),
        Both,
        Each,
        "the accuracy order o of the finite-difference stencil, 1 to 8",
    )
    .or_in_config("`1`"),
    key(
        "stencil",
        Keyword(&STENCIL_NAMES),
        Default("`backward`"),
        Both,
        Each,
        "how ỹ is estimated: a finite-difference stencil or a least-squares fit",
    )
    .or_in_config("`\"backward\"`"),
    key("stride", WholeNumber, Default("1"), Both, Each, "the stencil reads every k-th sample, 1 to 64")
        .or_in_config("`1`"),
    key(
        "window",
        WholeNumber,
        Optional,
        Both,
        Each,
        "the samples of a least-squares fit (required with `least_squares`)",
    ),
    key("degree", WholeNumber, Default("the embedding order"), Both, Each, "the degree of a least-squares fit")
        .or_in_config("the embedding order"),
    key("sample_time", Number, Required, Both, Each, "the sample time h in seconds").or_in_config("`0.001`"),
    key(
        "duration",
        Number,
        Required,
        Loop("the record's length is that of DATA.csv"),
        Config,
        "the simulated time in seconds",
    )
    .or_in_config("`5`"),
    key(
        "settling_time",
        Number,
        Default("0"),
        Loop("`observe` scores every sample of the record"),
        Config,
        "the time after which errors are scored",
    )
    .or_in_config("`1`"),
    key(
        "divergence_bound",
        Number,
        Default("1e6"),
        Loop("`observe` stops where the estimate leaves the runtime's bound 1e12"),
        Config,
        "a run stops as diverged when a state leaves this bound",
    )
    .or_in_config("`1e6`"),
    key(
        "action_delivery",
        Keyword(&["zero_order", "taylor"]),
        Default("`zero_order`"),
        Loop("an observer does not act"),
        Config,
        "how the action reaches the plant over a period",
    )
    .or_in_config("`\"zero_order\"`"),
    key("process_noise", Table, Required, Both, Each, "the process noise w").or_in_config("table 5.1's"),
    key("process_noise.sigma", Numbers, Required, Both, Each, "σ per state").or_in_config("`[0.05]`"),
    key("process_noise.smoothness", Number, Required, Both, Each, "the kernel width s in seconds")
        .or_in_config("`0.1`"),
    key(
        "process_noise.agent_smoothness",
        Number,
        Default("`smoothness`"),
        Both,
        Config,
        "the smoothness the agent assumes, if not the plant's",
    )
    .or_in_config("`smoothness`"),
    key(
        "process_noise.agent_precision",
        Keyword(&["ideal", "estimator"]),
        Optional,
        Both,
        Config,
        "refused with the fix: only the observation noise has an estimated precision",
    ),
    key(
        "process_noise.seed",
        WholeNumber,
        Default("a fixed seed"),
        Loop(OWN_NOISE),
        Config,
        "the seed of the simulated noise",
    )
    .or_in_config("`4`"),
    key(
        "process_noise.file",
        File,
        Optional,
        Loop(OWN_NOISE),
        Config,
        "a file of recorded noise samples, in place of a seed",
    ),
    key("observation_noise", Table, Required, Both, Each, "the observation noise z").or_in_config("table 5.1's"),
    key("observation_noise.sigma", Numbers, Required, Both, Each, "σ per output").or_in_config("`[0.05]`"),
    key("observation_noise.smoothness", Number, Required, Both, Each, "the kernel width s in seconds")
        .or_in_config("`0.1`"),
    key(
        "observation_noise.precision",
        Keyword(&["ideal", "estimator"]),
        Default("`ideal`"),
        Controller("an observer weighs ỹ with the ideal precision S(s_z²)⁻¹ ⊗ Σ_z⁻¹ of its generative model"),
        Macro,
        "the temporal precision the agent gives ỹ",
    ),
    key(
        "observation_noise.agent_smoothness",
        Number,
        Default("`smoothness`"),
        Both,
        Config,
        "the smoothness the agent assumes, if not the plant's",
    )
    .or_in_config("`smoothness`"),
    key(
        "observation_noise.agent_precision",
        Keyword(&["ideal", "estimator"]),
        Default("`ideal`"),
        Controller("an observer weighs ỹ with the ideal precision S(s_z²)⁻¹ ⊗ Σ_z⁻¹ of its generative model"),
        Config,
        "the temporal precision the agent gives ỹ",
    )
    .or_in_config("`\"ideal\"`"),
    key(
        "observation_noise.seed",
        WholeNumber,
        Default("a fixed seed"),
        Loop(OWN_NOISE),
        Config,
        "the seed of the simulated noise",
    )
    .or_in_config("`6`"),
    key(
        "observation_noise.file",
        File,
        Optional,
        Loop(OWN_NOISE),
        Config,
        "a file of recorded noise samples, in place of a seed",
    ),
    key("learning_rate", Table, Required, Both, Each, "the default learning rates (a macro observer's default α = 1)")
        .or_in_config("table 5.1's"),
    key("learning_rate.perception", Number, Required, Both, Each, "α_μ, the perception learning rate")
        .or_in_config("`0.2`"),
    key(
        "learning_rate.action",
        Number,
        Required,
        Controller("an observer does not act, so it has no action learning rate"),
        Each,
        "α_u, the action learning rate",
    )
    .or_in_config("`0.1`"),
    key(
        "update_form",
        Keyword(&UPDATE_FORM_NAMES),
        Default("the generator's choice"),
        Controller("an observer's update has one form, the gradient of its free energy"),
        Macro,
        "how the full-order perception update is evaluated",
    ),
    key(
        "forward_model",
        Keyword(&FORWARD_MODEL_NAMES),
        Default("`steady_state`"),
        Controller("an observer does not act, so it needs no forward model of its action"),
        Each,
        "the forward model G̃ of ỹ = G̃ũ",
    )
    .or_in_config("`\"steady_state\"`"),
    key(
        "prior_dynamics",
        Matrix,
        Optional,
        Controller("an observer's prior is the plant's own dynamics driven by its input"),
        Each,
        "the prior's own dynamics x' = A_prior (x − x_ref), n × n and Hurwitz; needed by a plant with an integrator",
    )
    .or_in_config("the plant's A"),
    key(
        "integrator",
        Keyword(&INTEGRATOR_NAMES),
        Default("`euler`; `exponential` for an observer"),
        Both,
        Each,
        "how the update is integrated over a sample",
    )
    .or_in_config("`\"euler\"`; `\"exponential\"` for an observer"),
    key(
        "plant_integration",
        Keyword(&PLANT_INTEGRATION_NAMES),
        Default("`euler`"),
        Loop("the data come from their own plant, and the tuning record is simulated by the exact zero-order hold"),
        Config,
        "how the simulated plant is advanced over a sample",
    )
    .or_in_config("`\"euler\"`"),
    key(
        "input_limits",
        Table,
        Optional,
        Controller("an observer does not act, so there is no action to limit"),
        Each,
        "bounds on the applied action ũ⁽⁰⁾",
    ),
    key("input_limits.min", Numbers, Required, Controller(""), Each, "the lower limit per input"),
    key("input_limits.max", Numbers, Required, Controller(""), Each, "the upper limit per input, above its `min`"),
    key(
        "set_point_schedule",
        Tables,
        Optional,
        Loop(NO_SET_POINT),
        Config,
        "set points that take effect at given times",
    ),
    key(
        "set_point_schedule.time",
        Number,
        Required,
        Controller(""),
        Config,
        "when the set point takes effect, in seconds",
    ),
    key("set_point_schedule.value", Numbers, Required, Controller(""), Config, "the set point, one value per state"),
    key("faults", Table, Optional, Loop(LOOP), Config, "faults of the output samples the agent receives"),
    key("faults.drop_rate", Number, Default("0"), Controller(""), Config, "the probability that a sample is lost")
        .or_in_config("`0`"),
    key("faults.seed", WholeNumber, Default("a fixed seed"), Controller(""), Config, "the seed of the drops")
        .or_in_config("`0`"),
    key("faults.bursts", Tables, Optional, Controller(""), Config, "runs of lost samples"),
    key("faults.bursts.start", Number, Required, Controller(""), Config, "when a burst starts, in seconds"),
    key("faults.bursts.length", WholeNumber, Required, Controller(""), Config, "how many samples a burst loses"),
    key("faults.outliers", Tables, Optional, Controller(""), Config, "samples replaced by a value"),
    key("faults.outliers.time", Number, Required, Controller(""), Config, "when, in seconds"),
    key("faults.outliers.value", Number, Required, Controller(""), Config, "the value the sample is replaced by"),
    key("role", Keyword(&ROLE_NAMES), Default("`controller`"), Both, Each, "what the description defines")
        .or_in_config("`\"controller\"`"),
    key(
        "input",
        Keyword(&INPUT_KIND_NAMES),
        Required,
        Observer,
        Each,
        "whether an observer's input is measured or estimated",
    )
    .or_in_config("`\"known\"`"),
    key("input_order", WholeNumber, Default("0"), Observer, Each, "the embedding order d of an observer's input")
        .or_in_config("`0`"),
    key(
        "input_prior",
        Table,
        Optional,
        Observer,
        Each,
        "the prior on an unknown input (required with `input: unknown`)",
    ),
    key("input_prior.mean", Numbers, Required, Observer, Each, "the prior mean per input"),
    key("input_prior.sigma", Numbers, Required, Observer, Each, "the prior σ per input"),
    key("input_prior.smoothness", Number, Default("the process noise's"), Observer, Each, "the prior's kernel width s")
        .or_in_config("the process noise's"),
    key(
        "tuning_seed",
        WholeNumber,
        Default("a fixed seed"),
        Observer,
        Config,
        "the seed of the record the Kalman filters are tuned on",
    )
    .or_in_config("`1000`"),
    key(
        "scalar",
        Keyword(&SCALAR_NAMES),
        Default("`f64`"),
        Controller(F64_OBSERVER),
        Macro,
        "the floating-point type the generated agent computes in",
    ),
    key(
        "output_range",
        Table,
        Optional,
        Controller("it bounds an f32 agent's rounding, and a generated observer computes in f64 only"),
        Macro,
        "the range of every output (required with `scalar: f32`)",
    ),
    key("output_range.min", Numbers, Required, Controller(""), Macro, "the lower bound per output"),
    key("output_range.max", Numbers, Required, Controller(""), Macro, "the upper bound per output, above its `min`"),
    key(
        "crate",
        Path,
        Default("`::activeinf`"),
        Both,
        Macro,
        "the path of the facade crate that generated code names, for a renamed dependency",
    ),
];

/// The key at `path`, if there is one.
pub fn find(path: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.path == path)
}

/// The keys `front_end` reads directly in `table` (`""` for the top
/// level), by their own names, in the table's order.
pub fn known(front_end: FrontEnd, table: &str) -> Vec<&'static str> {
    KEYS.iter()
        .filter(|k| k.read_by(front_end))
        .map(Key::split)
        .filter(|(parent, _)| *parent == table)
        .map(|(_, name)| name)
        .collect()
}

/// The keys an observer refuses that `front_end` reads, with the reason:
/// those with a reason of the specification's (the loop's own keys of a
/// configuration file give no reason here).
pub fn not_for_observer(front_end: FrontEnd) -> impl Iterator<Item = (&'static str, &'static str)> {
    KEYS.iter()
        .filter(move |k| k.read_by(front_end))
        .filter_map(|k| Some((k.path, k.not_for_observer().filter(|why| !why.is_empty())?)))
}

/// The keys only an observer reads, directly in `table`.
pub fn observer_only(front_end: FrontEnd, table: &str) -> Vec<&'static str> {
    KEYS.iter()
        .filter(|k| k.read_by(front_end) && k.roles == Roles::Observer)
        .map(Key::split)
        .filter(|(parent, _)| *parent == table)
        .map(|(_, name)| name)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_nested_key_has_its_table() {
        for k in KEYS {
            let (parent, _) = k.split();
            if parent.is_empty() {
                continue;
            }
            let table = find(parent).unwrap_or_else(|| panic!("{} has no table {parent}", k.path));
            assert!(matches!(table.value, ValueKind::Table | ValueKind::Tables), "{}", k.path);
            assert!(k.read_by(FrontEnd::Macro) <= table.read_by(FrontEnd::Macro), "{}", k.path);
            assert!(k.read_by(FrontEnd::Config) <= table.read_by(FrontEnd::Config), "{}", k.path);
        }
        let paths: Vec<&str> = KEYS.iter().map(|k| k.path).collect();
        for (i, path) in paths.iter().enumerate() {
            assert!(!paths[..i].contains(path), "{path} twice");
        }
    }

    #[test]
    fn each_front_end_sees_its_own_keys() {
        assert_eq!(known(FrontEnd::Macro, "plant"), ["A", "B", "C", "D"]);
        assert_eq!(known(FrontEnd::Macro, "observation_noise"), ["sigma", "smoothness", "precision"]);
        assert_eq!(
            known(FrontEnd::Config, "observation_noise"),
            ["sigma", "smoothness", "agent_smoothness", "agent_precision", "seed", "file"]
        );
        assert!(known(FrontEnd::Macro, "").contains(&"crate"));
        assert!(!known(FrontEnd::Config, "").contains(&"crate"));
        assert_eq!(observer_only(FrontEnd::Macro, ""), ["input", "input_order", "input_prior"]);
    }
}
