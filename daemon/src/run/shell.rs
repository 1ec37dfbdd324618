//! The ground-station side of the loop: the links, MAVLink routing between them, MAVLink 2
//! signing (SETUP_SIGNING handled here: the key never reaches a service or the tlog), the tlog.

use super::{unix_us, RunError};
use crate::autopilot::Out;
use crate::link::{self, Inbound, LinkHandle, LinkId};
use crate::persist::write_atomic_private;
use crate::signing::{self, Signing, Verdict};
use crate::tlog::Tlog;
use crate::wire::Encoder;
use mavlink::dialects::common::MavSeverity;
use mavlink::Message;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
// The loop's clock: tokio's, so that a test with paused time runs the whole shell.
use tokio::time::Instant;

/// STATUSTEXT (in chunks) to every link.
pub(super) fn texts(sev: MavSeverity, t: &str) -> Vec<Out> {
    crate::services::status_texts(sev, t).into_iter().map(|msg| Out { to: None, msg }).collect()
}

pub(super) struct Shell {
    pub(super) links: Vec<LinkHandle>,
    /// (sysid, compid) → link it was last heard on.
    routes: HashMap<(u8, u8), LinkId>,
    enc: Encoder,
    /// Encoder of the tlog-only records (own sequence numbers: the GCS links see no gaps).
    tlog_enc: Encoder,
    pub(super) tlog: Option<Tlog>,
    /// MAVLink 2 signing of the ground-station links (`signing.key` in the state directory).
    pub(super) signing: Signing,
    state_dir: PathBuf,
    signing_saved_at: Instant,
    /// The id of the last chunked STATUSTEXT sent.
    text_id: u16,
}

impl Shell {
    /// The shell of the ground-station links; a key file that cannot be read refuses the start
    /// (running unsigned after a damaged key file would silently drop the protection).
    pub(super) fn new(links: Vec<LinkHandle>, sysid: u8, tlog: Tlog, state_dir: &std::path::Path) -> Result<Self, RunError> {
        let kfile = state_dir.join(signing::KEY_FILE);
        let signing = match std::fs::read_to_string(&kfile) {
            Ok(text) => Signing::from_text(&text).map_err(|e| RunError::Refused(format!("{}: {e} (delete it to start without signing)", kfile.display())))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Signing::disabled(),
            Err(e) => return Err(RunError::Refused(format!("{}: {e}", kfile.display()))),
        };
        let mut sh = Shell {
            links,
            routes: HashMap::new(),
            enc: Encoder::new(sysid, 1),
            tlog_enc: Encoder::new(sysid, 1),
            tlog: Some(tlog),
            signing,
            state_dir: state_dir.to_path_buf(),
            signing_saved_at: Instant::now(),
            text_id: 0,
        };
        // The timestamp advanced on start is saved at once (a second restart advances again).
        sh.signing_upkeep(true);
        Ok(sh)
    }

    /// After the ready line: whether signing is on.
    pub(super) fn say_signing(&self) {
        if self.signing.enabled() {
            eprintln!("akrod: MAVLink 2 signing on ({}): unsigned frames other than RADIO_STATUS are dropped", self.state_dir.join(signing::KEY_FILE).display());
        }
    }

    /// Bytes to one link or all (signed per link when signing is on), and to the tlog (unsigned).
    fn deliver(&mut self, to: Option<LinkId>, bytes: Vec<u8>) {
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), &bytes);
        }
        let targets = match to {
            Some(l) => l.min(self.links.len())..(l + 1).min(self.links.len()),
            None => 0..self.links.len(),
        };
        if !self.signing.enabled() {
            let bytes = Arc::new(bytes);
            for l in &self.links[targets] {
                l.send(bytes.clone());
            }
            return;
        }
        for l in &self.links[targets] {
            l.send(Arc::new(self.signing.sign(l.id, &bytes, unix_us())));
        }
    }

    /// Telemetry for one link each (the per-link streams).
    pub(super) fn send_links(&mut self, outs: Vec<(LinkId, mavlink::dialects::common::MavMessage)>) {
        for (l, msg) in outs {
            let bytes = self.enc.encode(&msg);
            self.deliver(Some(l), bytes);
        }
    }

    /// A received frame: signing (unsigned / badly signed / replayed frames are dropped when a
    /// key is set), SETUP_SIGNING (handled here: never logged, forwarded or given to the
    /// services, it carries the key), then routing. True: for the services.
    pub(super) fn accept(&mut self, inb: &Inbound, our_sysid: u8) -> bool {
        let verdict = self.signing.check(inb.link, &inb.frame);
        if verdict != Verdict::Accept {
            let n = self.signing.rejected.total();
            if n.is_power_of_two() {
                tracing::warn!("signing: dropped a frame (msg {}, from {}/{}, link {}): {verdict:?}; {n} dropped so far", inb.frame.msgid, inb.frame.sysid, inb.frame.compid, inb.link);
            }
            return false;
        }
        if inb.frame.msgid == signing::ID_SETUP_SIGNING {
            self.setup_signing(&inb.frame, our_sysid);
            return false;
        }
        self.route(inb, our_sysid)
    }

    /// SETUP_SIGNING for us: the key (all zero: off) is saved first and used only once saved.
    /// "signing off" still goes out signed with the old key (the GCS that cleared it may still
    /// be checking signatures), "signing on" with the new one.
    fn setup_signing(&mut self, f: &crate::wire::RawFrame, our_sysid: u8) {
        let Some(mavlink::dialects::common::MavMessage::SETUP_SIGNING(s)) = f.decode() else { return };
        if s.target_system != our_sysid {
            return;
        }
        let mut next = self.signing.clone();
        next.advance(unix_us());
        next.setup(s.secret_key, s.initial_timestamp);
        let kfile = self.state_dir.join(signing::KEY_FILE);
        if let Err(e) = write_atomic_private(&kfile, next.to_text().as_bytes()) {
            self.send(texts(MavSeverity::MAV_SEVERITY_ERROR, &format!("SETUP_SIGNING: key not saved ({e}): signing unchanged")));
            return;
        }
        let t = if next.enabled() {
            format!("signing on: key from {}/{} saved; unsigned frames are now dropped", f.sysid, f.compid)
        } else {
            format!("signing off (all-zero key from {}/{})", f.sysid, f.compid)
        };
        eprintln!("akrod: {t}");
        if !next.enabled() {
            self.send(texts(MavSeverity::MAV_SEVERITY_NOTICE, &t));
        }
        self.signing.advance(unix_us());
        self.signing.setup(s.secret_key, s.initial_timestamp);
        self.signing_saved_at = Instant::now();
        if self.signing.enabled() {
            self.signing.saved_now();
            self.send(texts(MavSeverity::MAV_SEVERITY_NOTICE, &t));
        }
    }

    /// The signing timestamp follows the clock and is saved every 30 s (and when `force`d) while
    /// signing is on.
    fn signing_upkeep(&mut self, force: bool) {
        if !self.signing.enabled() {
            return;
        }
        self.signing.advance(unix_us());
        let due = force || self.signing_saved_at.elapsed() >= Duration::from_micros(signing::SAVE_PERIOD_US);
        if due && self.signing.needs_save() {
            self.signing_saved_at = Instant::now();
            match write_atomic_private(&self.state_dir.join(signing::KEY_FILE), self.signing.to_text().as_bytes()) {
                Ok(()) => self.signing.saved_now(),
                Err(e) => tracing::error!("saving the signing timestamp: {e}"),
            }
        }
    }

    /// What every ground-station link's parsers counted.
    pub(super) fn gcs_comm(&self) -> link::CommCounts {
        self.links.iter().fold(link::CommCounts::default(), |a, l| a + l.counters.get())
    }

    pub(super) fn send(&mut self, outs: Vec<Out>) {
        for mut o in outs {
            if let mavlink::dialects::common::MavMessage::STATUSTEXT(t) = &mut o.msg {
                tracing::info!(severity = t.severity as u8, "{}", crate::wire::from_char_array(&t.text));
                // A chunked text: its own id from here (its chunks leave together, first chunk first).
                if t.id != 0 {
                    if t.chunk_seq == 0 {
                        self.text_id = self.text_id.wrapping_add(1).max(1);
                    }
                    t.id = self.text_id;
                }
            }
            let bytes = self.enc.encode(&o.msg);
            self.deliver_to(o.to, bytes);
        }
    }

    /// Bytes for one peer (to the link it was last heard on; all links while unheard) or all.
    fn deliver_to(&mut self, peer: Option<(u8, u8)>, bytes: Vec<u8>) {
        let link = peer.and_then(|p| self.routes.get(&p)).copied();
        self.deliver(link, bytes);
    }

    /// A plant-link frame for the tlog (LOG_HIL), as it went over the link.
    pub(super) fn log_plant(&mut self, bytes: &[u8]) {
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), bytes);
        }
    }

    /// Every 500 ms and at the end: the tlog flushed, the signing timestamp kept.
    pub(super) fn upkeep(&mut self, force: bool) {
        if let Some(t) = &mut self.tlog {
            let _ = t.flush();
        }
        self.signing_upkeep(force);
    }

    /// Messages for the tlog only (the identification log), never sent to a link.
    pub(super) fn log_only(&mut self, msgs: Vec<mavlink::dialects::common::MavMessage>) {
        if let Some(t) = &mut self.tlog {
            for m in msgs {
                let _ = t.write(unix_us(), &self.tlog_enc.encode(&m));
            }
        }
    }

    pub(super) fn send_raw(&mut self, raw: Vec<(Option<(u8, u8)>, u32, Vec<u8>)>) {
        for (to, id, payload) in raw {
            let bytes = self.enc.encode_raw(id, &payload);
            self.deliver_to(to, bytes);
        }
    }

    /// MAVLink routing: learn where systems are; forward what is not (only) for us.
    fn route(&mut self, inb: &Inbound, our_sysid: u8) -> bool {
        let f = &inb.frame;
        self.routes.insert((f.sysid, f.compid), inb.link);
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), &f.bytes);
        }
        let target = f.decode().and_then(|m| m.target_system_id()).unwrap_or(0);
        if target != our_sysid && self.links.len() > 1 {
            let bytes = Arc::new(f.bytes.clone());
            let dest = self.routes.iter().find(|(k, _)| k.0 == target && target != 0).map(|(_, &l)| l);
            for l in &self.links {
                if l.id != inb.link && dest.is_none_or(|d| d == l.id) {
                    l.send(bytes.clone());
                }
            }
        }
        target == our_sysid || target == 0
    }
}
