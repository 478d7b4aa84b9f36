//! The scene file as written (TOML): the schema serde reads, before validation. Units are in
//! the key names.

use std::path::Path;

use serde::Deserialize;

use super::coords;
use super::domain::{Building, DesignWind, PowerBudget, Wind};
use super::SceneError;
use crate::model::{Atmosphere, Propulsion};
use crate::settings::SolverSettings;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    pub(super) name: Option<String>,
    pub(super) mission: MissionFile,
    pub(super) zone: ZoneFile,
    pub(super) ap: ApFile,
    pub(super) ues: UesFile,
    #[serde(default)]
    pub(super) wardens: Option<WardensFile>,
    pub(super) uirs: UavFile,
    pub(super) ucj: UavFile,
    pub(super) irs: IrsFile,
    pub(super) radio: RadioFile,
    pub(super) power: PowerBudget,
    pub(super) covertness: CovertnessFile,
    #[serde(default)]
    pub(super) solver: SolverSettings,
    pub(super) simulation: SimulationFile,
    #[serde(default)]
    pub(super) buildings: Vec<Building>,
    #[serde(default)]
    pub(super) events: Vec<EventFile>,
}

/// Willies that are no UE, on the ground.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WardensFile {
    #[serde(deserialize_with = "coords::exact_list")]
    pub(super) positions_m: Option<Vec<[f64; 2]>>,
}

/// One `[[events]]` entry: `kind` says which of the other fields it needs.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EventFile {
    pub(super) at_s: f64,
    pub(super) kind: String,
    #[serde(default, deserialize_with = "coords::exact_option")]
    pub(super) position_m: Option<[f64; 2]>,
    pub(super) ue: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MissionFile {
    pub(super) duration_s: f64,
    pub(super) slot_s: f64,
    pub(super) safety_distance_m: f64,
    pub(super) design_wind: Option<DesignWind>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ZoneFile {
    pub(super) radius_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ApFile {
    #[serde(deserialize_with = "coords::exact")]
    pub(super) position_m: [f64; 3],
}

/// UEs on the ground: either explicit positions, or a count drawn uniformly in an annulus
/// about the AP with a seed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UesFile {
    #[serde(default, deserialize_with = "coords::exact_list")]
    pub(super) positions_m: Option<Vec<[f64; 2]>>,
    pub(super) count: Option<usize>,
    pub(super) inner_radius_m: Option<f64>,
    pub(super) outer_radius_m: Option<f64>,
    pub(super) seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UavFile {
    #[serde(deserialize_with = "coords::exact")]
    pub(super) start_m: [f64; 3],
    pub(super) v_max_mps: f64,
    pub(super) a_max_mps2: f64,
    pub(super) body_radius_m: f64,
    pub(super) body_height_m: f64,
    pub(super) mass_kg: f64,
    #[serde(default)]
    pub(super) max_thrust_accel_mps2: Option<f64>,
    pub(super) propulsion: Propulsion,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct IrsFile {
    pub(super) lx: usize,
    pub(super) ly: usize,
    pub(super) spacing_x_m: f64,
    pub(super) spacing_y_m: f64,
    pub(super) phase_bits: Option<i64>,
    pub(super) amplitude: Option<AmplitudeFile>,
    pub(super) phase_error_std_rad: Option<f64>,
}

/// `[simulation.surface]`: a surface the twin flies in place of `[irs]`'s (its keys).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SurfaceFile {
    pub(super) phase_bits: Option<i64>,
    pub(super) amplitude: Option<AmplitudeFile>,
    pub(super) phase_error_std_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AmplitudeFile {
    pub(super) model: String,
    pub(super) beta_min: Option<f64>,
    pub(super) phase_offset_rad: Option<f64>,
    pub(super) steepness: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RadioFile {
    pub(super) carrier_hz: f64,
    pub(super) bandwidth_hz: f64,
    /// σ² as a total power, or as a density over the bandwidth with a noise figure.
    pub(super) noise_dbm: Option<f64>,
    pub(super) noise_dbm_per_hz: Option<f64>,
    pub(super) noise_figure_db: Option<f64>,
    pub(super) path_loss_exponent: f64,
    pub(super) kappa_per_m: Option<f64>,
    pub(super) atmosphere: Option<Atmosphere>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CovertnessFile {
    pub(super) epsilon: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SimulationFile {
    pub(super) physics_substeps: usize,
    pub(super) channel_uses: ChannelUsesFile,
    pub(super) trials: usize,
    pub(super) seed: u64,
    pub(super) wind: Option<Wind>,
    pub(super) slot_samples: Option<usize>,
    pub(super) replan_every_s: Option<f64>,
    pub(super) replan_tracking_m: Option<f64>,
    pub(super) surface: Option<SurfaceFile>,
}

/// ℵ as written: a whole number or a word (validated after; serde's untagged enums would
/// name the Rust type in their error).
#[derive(Debug)]
pub(super) enum ChannelUsesFile {
    Count(i64),
    Word(String),
}

impl<'de> Deserialize<'de> for ChannelUsesFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = ChannelUsesFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a positive integer or \"infinite\"")
            }
            fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<ChannelUsesFile, E> {
                Ok(ChannelUsesFile::Count(n))
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<ChannelUsesFile, E> {
                Ok(ChannelUsesFile::Count(i64::try_from(n).unwrap_or(i64::MAX)))
            }
            fn visit_str<E: serde::de::Error>(self, w: &str) -> Result<ChannelUsesFile, E> {
                Ok(ChannelUsesFile::Word(w.to_string()))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// serde's "unknown field `x`, expected one of `a`, `b`, …" (all 42 keys of `[solver]`) as
/// "unknown field `x`; did you mean `a`?", the known key nearest to it.
fn nearest_key(message: &str) -> String {
    let Some((head, list)) = message.split_once(", expected one of ") else { return message.to_string() };
    let Some(unknown) = head.strip_prefix("unknown field `").and_then(|h| h.strip_suffix('`')) else {
        return message.to_string();
    };
    let known = list.split(", ").map(|k| k.trim_matches('`'));
    match known.min_by_key(|k| strsim::damerau_levenshtein(unknown, k)) {
        Some(k) => format!("{head}; did you mean `{k}`?"),
        None => message.to_string(),
    }
}

pub(super) fn parse(text: &str, origin: &Path) -> Result<SceneFile, SceneError> {
    let parse_error = |field: String, err: &toml::de::Error| {
        let location = err
            .span()
            .map(|span| {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                format!("line {line}: ")
            })
            .unwrap_or_default();
        SceneError::Parse {
            file: origin.to_path_buf(),
            location,
            field,
            problem: super::limits::short_numbers(&nearest_key(&err.message().trim().replace('\n', " "))),
        }
    };
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error("(syntax)".into(), &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        parse_error(field, e.inner())
    })
}
