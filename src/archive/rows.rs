//! Lists of records stored as a small table, `{"columns": [...], "rows": [[...], ...]}`: the
//! names once instead of once per record, which keeps a campaign run's summary.json small,
//! and a reader that refuses a table whose columns are not the record's.

use serde::de::{DeserializeOwned, Error};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A record stored as one row.
pub trait Row: Sized {
    /// The row's values, in column order (a tuple or an array).
    type Values: Serialize + DeserializeOwned;
    fn columns() -> Vec<&'static str>;
    fn to_values(&self) -> Self::Values;
    fn from_values(values: Self::Values) -> Self;
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Table<V> {
    columns: Vec<String>,
    rows: Vec<V>,
}

pub fn serialize<T: Row, S: Serializer>(rows: &[T], s: S) -> Result<S::Ok, S::Error> {
    Table {
        columns: T::columns().iter().map(|c| c.to_string()).collect(),
        rows: rows.iter().map(Row::to_values).collect(),
    }
    .serialize(s)
}

pub fn deserialize<'de, T: Row, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    let t: Table<T::Values> = Table::deserialize(d)?;
    if t.columns != T::columns() {
        return Err(D::Error::custom(format!(
            "columns {:?} are not {:?}",
            t.columns,
            T::columns()
        )));
    }
    Ok(t.rows.into_iter().map(T::from_values).collect())
}
