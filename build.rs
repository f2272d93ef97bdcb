//! Compiles schemas/geardyn.proto without a system protoc (protox): the FileDescriptorSet is
//! embedded as the MCAP schema data (Foxglove's convention) and prost generates the structs.

use prost::Message;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=schemas/geardyn.proto");
    let fds = protox::compile(["geardyn.proto"], ["schemas"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("geardyn_fds.bin"), fds.encode_to_vec())?;
    prost_build::Config::new().compile_fds(fds)?;
    Ok(())
}
