//! Coordinates read strictly: an array of any other length is an error, where serde's fixed
//! arrays would drop the extra elements (a UE at `[x, y, 30]` once became `[x, y]`).

use serde::de::Error;
use serde::{Deserialize, Deserializer};

fn fixed<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    let len = v.len();
    v.try_into().map_err(|_| E::custom(format!("expected {N} numbers, got {len}")))
}

pub fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    fixed(Vec::<f64>::deserialize(d)?)
}

pub fn exact_list<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    let list = Vec::<Vec<f64>>::deserialize(d)?;
    list.into_iter()
        .enumerate()
        .map(|(i, v)| fixed(v).map_err(|e: D::Error| D::Error::custom(format!("entry {i}: {e}"))))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

pub fn exact_option<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error> {
    exact(d).map(Some)
}
