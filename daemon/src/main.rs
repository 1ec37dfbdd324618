//! akrod: the akro autopilot daemon (tokio shell). Being built under issue 7.
fn main() {
    eprintln!("akrod: the MAVLink shell is not built yet (issue 7)");
    std::process::exit(2);
}
