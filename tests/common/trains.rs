//! A small catalogue of test trains: a single pair, an idler train, one with ids that contain
//! `_`; the power split is the shipped Dong reference (`runs/dong2016/reference.toml`).

/// tests/data/trains/single_pair.toml (also read by the unit tests in src/).
pub const SINGLE_PAIR: &str = include_str!("../data/trains/single_pair.toml");

/// tests/data/trains/idler.toml.
pub const IDLER: &str = include_str!("../data/trains/idler.toml");

/// The single pair with ids that contain `_` (and a gear id that starts like a mesh id), so
/// nothing may split a channel name at its first `_`.
pub fn underscore_ids() -> String {
    SINGLE_PAIR
        .replace("\"g1\"", "\"sun_gear\"")
        .replace("\"g2\"", "\"m1_ring\"")
        .replace("[gears.g1]", "[gears.sun_gear]")
        .replace("[gears.g2]", "[gears.m1_ring]")
        .replace("[meshes.m1]", "[meshes.mesh_a]")
}
