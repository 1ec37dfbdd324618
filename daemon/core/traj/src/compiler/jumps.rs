//! DO_JUMP (MAV_CMD 177): the compiler synthesises one fixed trajectory before flight (eq. 6.1),
//! so the jumps are unrolled first into the order the items are flown in. The unrolled items
//! keep their mission seqs: MISSION_CURRENT and MISSION_ITEM_REACHED report the real item on
//! every pass.
//!
//! Semantics as ArduPilot's AP_Mission: param1 is the target seq, param2 the repeat count; each
//! DO_JUMP keeps its own counter for the whole flight (an outer loop passing an inner DO_JUMP
//! again does not reset it); a jump with repeats left counts one and continues at its target,
//! otherwise the mission continues after it. Differences: a repeat count of −1 (forever) is
//! refused, since a compiled trajectory is finite; a NAV_LOITER_UNLIM ends the flown sequence
//! (ArduPilot never completes it either).

use super::err;
use crate::error::{CompileError, Rule};
use crate::mission::{cmd, MissionItem};

/// Most items one flight may pass once the jumps are unrolled: bounds the trajectory (and its
/// compile time); ≈ 2000 items are hours of flight.
pub(super) const MAX_FLOWN_ITEMS: usize = 2000;

/// Target index and repeat count of a DO_JUMP, checked against the mission.
fn jump_of(items: &[MissionItem], it: &MissionItem) -> Result<(usize, u32), CompileError> {
    let [target, repeats, _, _] = it.params.map(|p| p as f64);
    let whole = |v: f64| v.is_finite() && v.fract() == 0.0;
    if !whole(target) || target < 0.0 || target as usize >= items.len() {
        return Err(err(it.seq, Rule::InvalidParam(1), format!("DO_JUMP target {target} is not an item of the mission (0..{})", items.len() - 1)));
    }
    if target as u16 == it.seq {
        return Err(err(it.seq, Rule::InvalidParam(1), "a DO_JUMP cannot jump to itself"));
    }
    if repeats == -1.0 {
        return Err(err(
            it.seq,
            Rule::InvalidParam(2),
            "repeat count -1 (forever) is not supported: the mission is compiled to a finite trajectory before flight; give a repeat count",
        ));
    }
    if !whole(repeats) || repeats < 0.0 {
        return Err(err(it.seq, Rule::InvalidParam(2), format!("repeat count {repeats} is not a whole number ≥ 0")));
    }
    Ok((target as usize, repeats.min(u32::MAX as f64) as u32))
}

/// The items in flight order from index `first` with the DO_JUMPs resolved (module doc). The
/// DO_JUMP items fly nothing and are left out. Every DO_JUMP of the mission is checked, also
/// those the flight from `first` does not pass.
pub(super) fn flight_order(items: &[MissionItem], first: usize) -> Result<Vec<MissionItem>, CompileError> {
    let jumps = items
        .iter()
        .map(|it| if it.command == cmd::DO_JUMP { jump_of(items, it).map(Some) } else { Ok(None) })
        .collect::<Result<Vec<_>, _>>()?;
    let mut runs = vec![0u32; items.len()];
    let mut out = Vec::new();
    let mut i = first;
    while i < items.len() {
        match jumps[i] {
            Some((target, repeats)) if runs[i] < repeats => {
                runs[i] += 1;
                i = target;
            }
            Some(_) => i += 1,
            None => {
                if out.len() == MAX_FLOWN_ITEMS {
                    let loop_seq = jumps.iter().position(Option::is_some).map_or(items[i].seq, |j| items[j].seq);
                    return Err(err(loop_seq, Rule::InvalidParam(2), format!("the jumps unroll to more than {MAX_FLOWN_ITEMS} flown items")));
                }
                out.push(items[i]);
                if items[i].command == cmd::NAV_LOITER_UNLIM {
                    break;
                }
                i += 1;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jump(seq: u16, target: f32, repeats: f32) -> MissionItem {
        MissionItem::new(seq, cmd::DO_JUMP).with_params([target, repeats, 0.0, 0.0])
    }

    fn seqs(items: &[MissionItem], first: usize) -> Vec<u16> {
        flight_order(items, first).unwrap().iter().map(|i| i.seq).collect()
    }

    #[test]
    fn repeats_the_loop_and_continues_after_it() {
        let wp = |s| MissionItem::new(s, cmd::NAV_WAYPOINT);
        let items = [wp(0), wp(1), wp(2), jump(3, 1.0, 2.0), wp(4)];
        assert_eq!(seqs(&items, 0), vec![0, 1, 2, 1, 2, 1, 2, 4]);
        // Starting inside or after the loop.
        assert_eq!(seqs(&items, 2), vec![2, 1, 2, 1, 2, 4]);
        assert_eq!(seqs(&items, 4), vec![4]);
        // Repeat 0: no jump.
        let items0 = [wp(0), wp(1), jump(2, 0.0, 0.0), wp(3)];
        assert_eq!(seqs(&items0, 0), vec![0, 1, 3]);
    }

    #[test]
    fn nested_jumps_keep_their_counters_for_the_whole_flight() {
        let wp = |s| MissionItem::new(s, cmd::NAV_WAYPOINT);
        // Inner 1..2 once, outer 0..3 once: the inner counter is used up on the first pass.
        let items = [wp(0), wp(1), jump(2, 1.0, 1.0), jump(3, 0.0, 1.0), wp(4)];
        assert_eq!(seqs(&items, 0), vec![0, 1, 1, 0, 1, 4]);
    }

    #[test]
    fn bad_jumps_are_refused_naming_the_item() {
        let wp = |s| MissionItem::new(s, cmd::NAV_WAYPOINT);
        for (j, rule) in [
            (jump(1, 5.0, 1.0), Rule::InvalidParam(1)),
            (jump(1, -1.0, 1.0), Rule::InvalidParam(1)),
            (jump(1, 0.5, 1.0), Rule::InvalidParam(1)),
            (jump(1, 1.0, 1.0), Rule::InvalidParam(1)),
            (jump(1, 0.0, -1.0), Rule::InvalidParam(2)),
            (jump(1, 0.0, -3.0), Rule::InvalidParam(2)),
            (jump(1, 0.0, f32::NAN), Rule::InvalidParam(2)),
        ] {
            let e = flight_order(&[wp(0), j, wp(2)], 0).unwrap_err();
            assert_eq!((e.item, e.rule), (Some(1), rule), "{j:?}: {e}");
        }
        // A jump the flight does not pass is checked too.
        let e = flight_order(&[wp(0), jump(1, 7.0, 1.0), wp(2)], 2).unwrap_err();
        assert_eq!(e.item, Some(1));
        // Too many flown items.
        let e = flight_order(&[wp(0), wp(1), jump(2, 0.0, 5000.0)], 0).unwrap_err();
        assert_eq!((e.item, e.rule), (Some(2), Rule::InvalidParam(2)), "{e}");
    }

    #[test]
    fn loiter_unlimited_ends_the_flight() {
        let wp = |s| MissionItem::new(s, cmd::NAV_WAYPOINT);
        let items = [wp(0), MissionItem::new(1, cmd::NAV_LOITER_UNLIM), wp(2)];
        assert_eq!(seqs(&items, 0), vec![0, 1]);
        assert_eq!(seqs(&items, 2), vec![2]);
    }
}
