//! A measured quantity: a value with an optional 1σ uncertainty.

use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A value with its 1σ uncertainty, when one is known, in the same unit.
///
/// In TOML it is written either as the plain value (`separation_m = 1206.0`,
/// no uncertainty) or as a table (`separation_m = { value = 1144.0, sigma =
/// 70.0 }`). An override that writes the plain value replaces the quantity
/// whole, uncertainty included; one that writes `separation_m.value = …`
/// keeps the base's `sigma`.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured<T> {
    /// Nominal value.
    pub value: T,
    /// 1σ uncertainty (same unit and shape as `value`), if known.
    pub sigma: Option<T>,
}

impl<T> Measured<T> {
    /// A value without a stated uncertainty.
    pub fn exact(value: T) -> Self {
        Self { value, sigma: None }
    }

    /// A value with its 1σ uncertainty.
    pub fn with_sigma(value: T, sigma: T) -> Self {
        Self {
            value,
            sigma: Some(sigma),
        }
    }
}

/// The table form `{ value = …, sigma = … }`.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct MeasuredTable<T> {
    value: T,
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    sigma: Option<T>,
}

fn none<T>() -> Option<T> {
    None
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Measured<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(deserializer)? {
            toml::Value::Table(table) => {
                let parsed: MeasuredTable<T> = table
                    .try_into()
                    .map_err(|error: toml::de::Error| D::Error::custom(error.message()))?;
                Ok(Self {
                    value: parsed.value,
                    sigma: parsed.sigma,
                })
            }
            plain => plain
                .try_into()
                .map(Self::exact)
                .map_err(|error: toml::de::Error| D::Error::custom(error.message())),
        }
    }
}

impl<T: Serialize> Serialize for Measured<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match &self.sigma {
            None => self.value.serialize(serializer),
            Some(sigma) => MeasuredTable {
                value: &self.value,
                sigma: Some(sigma),
            }
            .serialize(serializer),
        }
    }
}
