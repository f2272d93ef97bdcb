//! schemas/ describes what the code writes: the Parquet columns (trajectory_columns.json) and
//! the MCAP messages (geardyn.proto). Both are checked against the code and the README.

use crate::common;

use serde_json::Value;

fn columns_json() -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(common::repo().join("schemas/trajectory_columns.json")).unwrap(),
    )
    .unwrap()
}

/// The concrete columns the JSON spec describes for a train, in the spec's own order: `t`,
/// then for every gear the `<gear>_` patterns as listed, then for every mesh the `<mesh>_` ones;
/// an owner's `<j>` patterns once per column it records (`(id, columns)`), `<mesh>_lsc` for the
/// `branch` meshes only, `_axial_force` for the `axial` gears and meshes only.
fn spec_columns(
    doc: &Value,
    gears: &[(&str, usize)],
    meshes: &[(&str, usize)],
    (branch, axial): (&[&str], &[&str]),
) -> Vec<(String, String, String, String)> {
    let spec = doc["columns"].as_array().unwrap();
    let field = |c: &Value, k: &str| c[k].as_str().unwrap().to_string();
    let mut out = Vec::new();
    for c in spec
        .iter()
        .filter(|c| !c["name"].as_str().unwrap().contains('<'))
    {
        out.push((
            field(c, "name"),
            field(c, "type"),
            field(c, "unit"),
            field(c, "meaning"),
        ));
    }
    for (pattern, owners) in [("<gear>", gears), ("<mesh>", meshes)] {
        for &(o, columns) in owners {
            for c in spec
                .iter()
                .filter(|c| c["name"].as_str().unwrap().starts_with(pattern))
            {
                let name = field(c, "name").replace(pattern, o);
                if name == format!("{o}_lsc") && !branch.contains(&o) {
                    continue;
                }
                if name == format!("{o}_axial_force") && !axial.contains(&o) {
                    continue;
                }
                let names: Vec<String> = if name.contains("<j>") {
                    (0..columns)
                        .map(|j| name.replace("<j>", &j.to_string()))
                        .collect()
                } else {
                    vec![name]
                };
                for name in names {
                    out.push((
                        name,
                        field(c, "type"),
                        field(c, "unit"),
                        field(c, "meaning"),
                    ));
                }
            }
        }
    }
    out
}

#[test]
fn parquet_columns_match_the_schema_file() {
    // The underscore train too: owners are not found by splitting names at `_`.
    // And a per-pair mesh that records its pair forces (two columns at eps = 1.6).
    let spur = common::example_path("spur_pair");
    for compiled in [
        common::compiled("reference", &[]),
        common::compiled_from_str(&common::trains::underscore_ids(), &[]),
        common::compiled_at(&spur, &common::s(&["meshes.*.contact.pair_forces=true"])),
        common::compiled_at(&common::example_path("helical_split"), &[]),
    ] {
        let model = &compiled.model;
        let doc = columns_json();
        let gears: Vec<(&str, usize)> = model.gears.iter().map(|g| (g.id.as_str(), 0)).collect();
        let meshes: Vec<(&str, usize)> = model
            .meshes
            .iter()
            .map(|m| (m.common.id.as_str(), m.pair_force_columns()))
            .collect();
        // The branch meshes, as load sharing finds them.
        let branch: Vec<&str> = geardyn::load_sharing::branch_sets_of(model)
            .into_iter()
            .flat_map(|b| b.meshes)
            .map(|s| model.meshes[s].common.id.as_str())
            .collect();
        // The helical meshes and their gears.
        let axial_gears = geardyn::sample::axial_gears(model.gears.len(), &model.meshes);
        let axial: Vec<&str> = model
            .gears
            .iter()
            .zip(&axial_gears)
            .filter(|(_, a)| **a)
            .map(|(g, _)| g.id.as_str())
            .chain(
                model
                    .meshes
                    .iter()
                    .filter(|m| m.is_helical())
                    .map(|m| m.common.id.as_str()),
            )
            .collect();
        let expected = spec_columns(&doc, &gears, &meshes, (&branch, &axial));
        let layout = geardyn::sample::ChannelLayout::of(model);
        let channels = layout.channels();
        assert_eq!(channels.len(), expected.len());
        for (c, (name, ty, unit, meaning)) in channels.iter().zip(&expected) {
            assert_eq!(&c.name, name, "column order of the spec");
            assert_eq!(
                serde_json::to_value(c.ty).unwrap(),
                Value::String(ty.clone()),
                "{name}"
            );
            assert_eq!(c.unit, unit, "{name}");
            assert!(
                c.meaning.ends_with(meaning.as_str()),
                "{name}: `{}` vs `{meaning}`",
                c.meaning
            );
        }
        let mut metadata: Vec<String> = geardyn::run::file_metadata(
            model,
            &compiled.provenance,
            geardyn::archive::format::Precision::F64,
        )
        .into_iter()
        .map(|(k, _)| k)
        .collect();
        metadata.sort();
        let mut documented: Vec<String> = doc["file_metadata"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        documented.sort();
        assert_eq!(metadata, documented);
    }
}

#[test]
fn readme_documents_every_column_pattern_and_unit() {
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    for c in columns_json()["columns"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| `{name}` |")))
            .unwrap_or_else(|| panic!("README has no row for {name}"));
        assert!(
            row.contains(c["unit"].as_str().unwrap()),
            "README row for {name} lacks its unit: {row}"
        );
    }
}

#[test]
fn proto_fields_are_the_trajectory_quantities() {
    let proto = std::fs::read_to_string(common::repo().join("schemas/geardyn.proto")).unwrap();
    let names = geardyn::sample::GearQuantity::ALL
        .iter()
        .map(|q| q.name())
        .chain(geardyn::sample::MeshQuantity::ALL.iter().map(|q| q.name()));
    for q in names.chain(["pair_forces", "lsc", "axial_force"]) {
        assert!(
            proto.contains(&format!(" {q} = ")),
            "geardyn.proto lacks field {q}"
        );
    }
    // The descriptor set embedded in MCAP files is the compiled .proto.
    use prost::Message;
    let fds = prost_types::FileDescriptorSet::decode(geardyn::sinks::mcap::DESCRIPTOR_SET).unwrap();
    let names: Vec<String> = fds.file[0]
        .message_type
        .iter()
        .map(|m| m.name().to_string())
        .collect();
    assert_eq!(
        names,
        ["GearStates", "GearState", "MeshStates", "MeshState"]
    );
}

#[test]
fn readme_scenario_example_uses_real_field_names() {
    // The example in "Scenario format" shows one gear, shaft and mesh: it must deserialize as a
    // scenario (every key and type right), though it is not a complete train.
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let section = readme.split("## Scenario format").nth(1).unwrap();
    let block = section
        .split("```toml")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let parsed: Result<geardyn::scenario::Scenario, _> = toml::from_str(block);
    let s = parsed.unwrap_or_else(|e| panic!("README scenario example: {e}"));
    assert_eq!(
        s.meshes["m1"].modification.shape,
        geardyn::scenario::ModificationShape::Ramp
    );
    // The campaign example likewise parses as a campaign up to the base file.
    let section = readme.split("## Campaigns").nth(1).unwrap();
    let block = section
        .split("```toml")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let c = geardyn::campaign::Campaign::from_str(
        block,
        "README campaign",
        &common::repo().join("runs/dong2016"),
    );
    let c = c.unwrap_or_else(|e| panic!("README campaign example: {e}"));
    // 21 values of rho x 1,000 draws of the random axis.
    assert_eq!(c.points.len(), 21 * 1000);
    assert!(c.axes[1].is_random());
}
