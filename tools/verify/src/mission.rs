//! The mission a campaign flies: a QGC WPL file, a QGC `.plan`, or one of the built-in shows
//! (`@demo-show`, `@demo-show-roll29`, `@lockstep-show`), with its home and fence.

use akro_core::{FenceGeometry, MissionItem};

/// A mission and where it is flown.
#[derive(Debug, Clone)]
pub struct Mission {
    /// As given on the command line (it goes into the replay command).
    pub spec: String,
    pub items: Vec<MissionItem>,
    /// Home (latitude, longitude [deg], ground altitude MSL [m]); None: the core's default home.
    pub home: Option<[f64; 3]>,
    /// Fence zones the flight must stay in (a `.plan`'s geoFence); empty: no fence.
    pub fence: FenceGeometry,
    /// Planned duration from a start on the ground at home [s] (the compiled trajectory's; None
    /// if it does not compile: the core will refuse it with the reason).
    pub planned_s: Option<f64>,
}

/// The built-in missions: (name, what it is).
pub const BUILTIN: &[(&str, &str)] = &[
    ("@demo-show", "akro_traj::demo::show_mission, the 4-minute demo show at 102 m (roll entered level at 22 m/s)"),
    ("@demo-show-roll29", "the demo show with its aileron roll at the compiler's default 29 m/s dive entry (p1 = 0)"),
    ("@lockstep-show", "akro_lockstep::show_mission, the 105 m show of the closed-loop tests"),
];

impl Mission {
    /// Load `spec`: a built-in name, a `.plan` (by extension, or a text starting with `{`) or a
    /// WPL file (its home line, if any, is the home).
    pub fn load(spec: &str) -> Result<Self, String> {
        let builtin = |items| Ok(Self::new(spec, items, None, FenceGeometry::default()));
        match spec {
            "@demo-show" => return builtin(akro_core::traj::demo::show_mission()),
            "@demo-show-roll29" => return builtin(akro_core::traj::demo::show_mission_roll_29()),
            "@lockstep-show" => return builtin(akro_lockstep::show_mission()),
            s if s.starts_with('@') => {
                let names: Vec<_> = BUILTIN.iter().map(|b| b.0).collect();
                return Err(format!("{s}: no such built-in mission (there are {})", names.join(", ")));
            }
            _ => {}
        }
        let text = std::fs::read_to_string(spec).map_err(|e| format!("{spec}: {e}"))?;
        if spec.ends_with(".plan") || text.trim_start().starts_with('{') {
            let p = crate::plan::parse(&text).map_err(|e| format!("{spec}: {e}"))?;
            return Ok(Self::new(spec, p.items, Some(p.home), p.fence));
        }
        let home = akro_lockstep::wpl::home_line(&text);
        let mut o = akro_lockstep::SimOptions::new(0);
        if let Some(h) = home {
            o.core.home = akro_core::frames::GeoHome { lat_deg: h[0], lon_deg: h[1], alt_msl_m: h[2] };
        }
        let geo = o.core.home;
        geo.check().map_err(|e| format!("{spec}: home line: {e}"))?;
        let items = akro_lockstep::wpl::parse(&text, &geo).map_err(|e| format!("{spec}: {e}"))?;
        Ok(Self::new(spec, items, home, FenceGeometry::default()))
    }

    fn new(spec: &str, items: Vec<MissionItem>, home: Option<[f64; 3]>, fence: FenceGeometry) -> Self {
        let mut m = Self { spec: spec.to_string(), items, home, fence, planned_s: None };
        m.planned_s = m.planned_duration_s();
        m
    }

    /// Compile the mission for [`Mission::planned_s`].
    fn planned_duration_s(&self) -> Option<f64> {
        use akro_core::traj::{compile_mission, Envelope, StartState};
        let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
        compile_mission(&self.items, 0, &start, &akro_core::params::HeliParams::akroheli(), &Envelope::default()).ok().map(|p| p.duration_s())
    }

    /// Display name of item `seq` (the maneuver names of the aerobatic commands).
    pub fn item_name(&self, seq: u16) -> String {
        use akro_core::traj::cmd;
        let c = self.items.iter().find(|i| i.seq == seq).map_or(0, |i| i.command);
        match c {
            cmd::LOOP => "loop".into(),
            cmd::AILERON_ROLL => "aileron roll".into(),
            cmd::HAMMERHEAD => "hammerhead".into(),
            cmd::TO_INVERTED => "half loop".into(),
            cmd::TO_REGULAR => "pull-out".into(),
            cmd::PIROUETTE => "pirouette".into(),
            cmd::FLIP => "flip".into(),
            cmd::FUNNEL => "funnel".into(),
            cmd::NAV_TAKEOFF => "takeoff".into(),
            cmd::NAV_WAYPOINT => "waypoint".into(),
            cmd::NAV_LOITER_TURNS => "circle".into(),
            cmd::NAV_LOITER_TIME => "loiter".into(),
            cmd::NAV_LAND => "land".into(),
            cmd::NAV_RETURN_TO_LAUNCH => "return to launch".into(),
            other => format!("command {other}"),
        }
    }
}
