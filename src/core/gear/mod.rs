//! From gear geometry to mesh stiffness and per-pair contact (CONTACT.md): involute geometry of
//! a pair, ISO 6336-1 method B, the potential-energy stiffness of a tooth pair along its path,
//! the per-pair contact law with tip and root relief, and the static transmission error.
//! Pure functions of their inputs, unit-tested against the contract's section 7.

pub mod contact;
pub mod geometry;
pub mod helical;
pub mod iso6336;
pub mod pe;
pub mod slices;
pub mod ste;
