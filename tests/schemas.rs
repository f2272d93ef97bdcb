//! schemas/ describes what the code writes: the Parquet columns (trajectory_columns.json) and
//! the MCAP messages (geardyn.proto). Both are checked against the code and the README.

mod common;

use serde_json::Value;

fn columns_json() -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(common::repo().join("schemas/trajectory_columns.json")).unwrap(),
    )
    .unwrap()
}

#[test]
fn parquet_columns_match_the_schema_file() {
    let model = common::model("reference", &[]);
    let doc = columns_json();
    let spec = doc["columns"].as_array().unwrap();
    let mut expected = Vec::new();
    for c in spec {
        let name = c["name"].as_str().unwrap();
        let owners: Vec<String> = if name.starts_with("<gear>") {
            model.gears.iter().map(|g| g.id.clone()).collect()
        } else if name.starts_with("<mesh>") {
            model.meshes.iter().map(|m| m.id.clone()).collect()
        } else {
            vec![String::new()]
        };
        for o in owners {
            let concrete = name.replace("<gear>", &o).replace("<mesh>", &o);
            expected.push((
                concrete,
                c["type"].as_str().unwrap().to_string(),
                c["unit"].as_str().unwrap().to_string(),
                c["meaning"].as_str().unwrap().to_string(),
            ));
        }
    }
    // Columns are ordered t, all gear quantities of each gear, then each mesh's.
    expected.sort_by_key(|e| {
        geardyn::sample::channels(&model)
            .iter()
            .position(|c| c.name == e.0)
            .unwrap_or(usize::MAX)
    });
    let channels = geardyn::sample::channels(&model);
    assert_eq!(channels.len(), expected.len());
    for (c, (name, ty, unit, meaning)) in channels.iter().zip(&expected) {
        assert_eq!(&c.name, name);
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
    let mut metadata: Vec<String> = geardyn::run::file_metadata(&model)
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    metadata.sort();
    let documented: Vec<String> = doc["file_metadata"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(metadata, documented);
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
    for (q, _, _) in geardyn::sample::GEAR_QUANTITIES
        .iter()
        .chain(&geardyn::sample::MESH_QUANTITIES)
    {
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
    assert_eq!(names, ["GearState", "MeshState"]);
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
    assert_eq!(c.points.len(), 21);
}
