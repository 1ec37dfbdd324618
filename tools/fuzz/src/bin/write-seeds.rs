//! Writes every target's seeds (akro_fuzz::seeds) to fuzz/corpus/<target>/, replacing the
//! seed files of the same name (other files there, e.g. regression inputs, are kept).
fn main() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/corpus");
    for (name, _) in akro_fuzz::TARGETS {
        let dir = std::path::Path::new(root).join(name);
        std::fs::create_dir_all(&dir).expect("corpus directory");
        for (file, bytes) in akro_fuzz::seeds(name) {
            std::fs::write(dir.join(&file), &bytes).expect("seed file");
            println!("{name}/{file}: {} bytes", bytes.len());
        }
    }
}
