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

/// A row of an id followed by N numbers, stored flat (`["m1", 2.6, 0.04, ...]`) so that the
/// table reads as one row per record in any JSON reader (pandas: `DataFrame(rows, columns=...)`).
#[derive(Debug, Clone, PartialEq)]
pub struct IdAndNumbers<const N: usize>(pub String, pub [f64; N]);

impl<const N: usize> Serialize for IdAndNumbers<N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(1 + N)?;
        t.serialize_element(&self.0)?;
        for v in &self.1 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de, const N: usize> Deserialize<'de> for IdAndNumbers<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for Visit<N> {
            type Value = IdAndNumbers<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "a row of an id and {N} numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Self::Value, A::Error> {
                let id: String = a
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                let mut v = [0.0; N];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = a
                        .next_element()?
                        .ok_or_else(|| A::Error::invalid_length(k + 1, &self))?;
                }
                if a.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(A::Error::invalid_length(N + 2, &self));
                }
                Ok(IdAndNumbers(id, v))
            }
        }
        d.deserialize_tuple(1 + N, Visit::<N>)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_and_numbers_is_one_flat_row() {
        let r = IdAndNumbers("m1".into(), [1.5, 2.0]);
        let text = serde_json::to_string(&r).unwrap();
        assert_eq!(text, r#"["m1",1.5,2.0]"#);
        assert_eq!(serde_json::from_str::<IdAndNumbers<2>>(&text).unwrap(), r);
        for bad in [r#"["m1",1.5]"#, r#"["m1",1.5,2.0,3.0]"#, r#"[1,2,3]"#] {
            assert!(
                serde_json::from_str::<IdAndNumbers<2>>(bad).is_err(),
                "{bad}"
            );
        }
    }
}
