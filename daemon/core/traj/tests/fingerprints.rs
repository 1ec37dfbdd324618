//! The compiled demo shows, pinned bit for bit (`CompiledTrajectory::fingerprint`): the
//! compiler's speed-ups (issue 16) must not change any result. A change of the trajectory on
//! purpose updates the pinned value (the failure prints the new one); the lockstep show is
//! pinned in akro-tests (`show::compiled_show_unchanged`).

use super::common;
use akro_traj::*;
use common::*;

fn fingerprint(items: &[MissionItem]) -> u64 {
    compile(items, &ground_start(), &params(), &Envelope::default()).expect("compiles").fingerprint()
}

#[test]
fn demo_shows_compile_bit_identical() {
    let got = [fingerprint(&demo::show_mission()), fingerprint(&demo::show_mission_roll_29())];
    println!("fingerprints: {:#018x} {:#018x}", got[0], got[1]);
    assert_eq!(got, [0x503a1cbc292bb071, 0x6065e3fcb046fea3], "compiled demo show changed: fingerprints {:#018x} {:#018x}", got[0], got[1]);
}
