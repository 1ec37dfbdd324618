//! Where along a compiled trajectory an engine failure could still glide to a landing site
//! (issue 20): the mission compiler's autorotation planning, reported when a mission is loaded.
//!
//! Not in the thesis (its rotor is governed, sec. 2.2.2). The rule is the one the core's
//! autorotation picks its site with ([`glide_reach_m`]): from height h above home's ground a
//! site (home or a rally point) is in reach within (h − 15 m)·1.2 — the 15 m the entry and the
//! flare need, and a glide ratio of 1.2 (11 m/s over ≈ 9 m/s of sink, measured in the
//! autorotation campaign). Nodes every 0.2 s, so a gap shorter than that is not seen.

use crate::node::CompiledTrajectory;

/// Height the entry and the flare need before the glide reaches anything [m].
pub const RESERVE_HEIGHT_M: f64 = 15.0;
/// Glide ratio assumed for the reach: horizontal over vertical distance [-].
pub const GLIDE_RATIO_ASSUMED: f64 = 1.2;
/// A site this near is right below: the descent goes down onto it, in reach at any height [m]
/// (the core's autorotation counts it as reached from the same distance).
pub const OVER_SITE_M: f64 = 10.0;
/// Gaps closer than this are one [s] (a turn that dips in and out of reach is one stretch).
const MERGE_S: f64 = 2.0;

/// How far an autorotation glides from height `h_agl_m` above the landing ground [m].
pub fn glide_reach_m(h_agl_m: f64) -> f64 {
    (h_agl_m - RESERVE_HEIGHT_M).max(0.0) * GLIDE_RATIO_ASSUMED
}

/// A stretch of the flight from which no site is in gliding reach.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachGap {
    /// Trajectory time of its first and last node [s].
    pub from_s: f64,
    pub to_s: f64,
    /// Mission items flown in it (first, last), when the nodes name them.
    pub items: Option<(u16, u16)>,
    /// Where it is worst: the distance to the nearest site beyond the reach [m], the item, the
    /// distance and the reach there [m].
    pub shortfall_m: f64,
    pub worst_item: Option<u16>,
    pub worst_distance_m: f64,
    pub worst_reach_m: f64,
}

/// The whole trajectory judged.
#[derive(Debug, Clone, PartialEq)]
pub struct GlideReachReport {
    pub duration_s: f64,
    /// Time out of reach: the nodes out of reach × their spacing [s].
    pub out_of_reach_s: f64,
    pub gaps: Vec<ReachGap>,
}

impl GlideReachReport {
    /// The announcement, None when every node is in reach. One line: how long, which items, the
    /// worst point, what to do.
    pub fn summary(&self) -> Option<String> {
        let worst = self.gaps.iter().max_by(|a, b| a.shortfall_m.total_cmp(&b.shortfall_m))?;
        let (lo, hi) = self
            .gaps
            .iter()
            .filter_map(|g| g.items)
            .fold((u16::MAX, 0u16), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)));
        let items = match (lo, hi) {
            (u16::MAX, _) => String::new(),
            (a, b) if a == b => format!(" (item {a})"),
            (a, b) => format!(" (items {a}–{b})"),
        };
        let at = worst.worst_item.map_or(String::new(), |s| format!(" at item {s}"));
        Some(format!(
            "Autorotation: no landing site in gliding reach for {:.0} s of the {:.0} s flight{items}; worst{at}: {:.0} m to the nearest site, reach {:.0} m: add a rally point or fly higher",
            self.out_of_reach_s,
            self.duration_s,
            worst.worst_distance_m,
            worst.worst_reach_m
        ))
    }
}

/// Judge every node of `t`: in reach when the nearest of `sites_ne_m` (home first, then the
/// rally points; north/east [m]) is within [`glide_reach_m`] of the node's height above
/// `ground_z_ned_m` (home's ground), or within [`OVER_SITE_M`] of it.
pub fn glide_reach(t: &CompiledTrajectory, sites_ne_m: &[[f64; 2]], ground_z_ned_m: f64) -> GlideReachReport {
    let mut gaps: Vec<ReachGap> = Vec::new();
    let mut out_nodes = 0usize;
    // A node that names no item (the hover after the last) belongs to the item before it.
    let mut last_seq = None;
    for n in &t.nodes {
        last_seq = n.item_seq.or(last_seq);
        let [north, east, z] = n.pos_ned_m;
        let reach = glide_reach_m(ground_z_ned_m - z);
        let d = sites_ne_m.iter().map(|s| (s[0] - north).hypot(s[1] - east)).fold(f64::INFINITY, f64::min);
        if d <= reach || d <= OVER_SITE_M {
            continue;
        }
        out_nodes += 1;
        let shortfall = d - reach;
        let seq = last_seq;
        match gaps.last_mut() {
            Some(g) if n.t_s - g.to_s <= MERGE_S => {
                g.to_s = n.t_s;
                if let Some(s) = seq {
                    g.items = Some(g.items.map_or((s, s), |(a, b)| (a.min(s), b.max(s))));
                }
                if shortfall > g.shortfall_m {
                    (g.shortfall_m, g.worst_item, g.worst_distance_m, g.worst_reach_m) = (shortfall, seq, d, reach);
                }
            }
            _ => gaps.push(ReachGap {
                from_s: n.t_s,
                to_s: n.t_s,
                items: seq.map(|s| (s, s)),
                shortfall_m: shortfall,
                worst_item: seq,
                worst_distance_m: d,
                worst_reach_m: reach,
            }),
        }
    }
    GlideReachReport { duration_s: t.duration_s(), out_of_reach_s: out_nodes as f64 * t.dt_node_s, gaps }
}
