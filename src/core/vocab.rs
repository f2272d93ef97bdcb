//! One vocabulary for what geardyn writes: the names of enum values on disk.

/// The name an enum value has on disk: its serde name (`"potential_energy"`, `"up"`), so a
/// message, a column value and a file all spell it the same way. A value that serialises to
/// something other than a string (never an enum of unit variants) gives its Debug text.
pub fn serde_name<T: serde::Serialize + std::fmt::Debug>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        _ => format!("{value:?}"),
    }
}
