//! `qftr live --foxglove [PORT]`: the live scans, the lasers' poses and the tracks served to
//! Foxglove over its WebSocket protocol (the `foxglove` crate's server), in the channels and
//! official schemas `qftr track --mcap` writes (`qftr_scenarios::formats::track_mcap`):
//! `/laser/<k>` (`foxglove.LaserScan`), `/tf` (`foxglove.FrameTransforms`) and `/tracks`
//! (`foxglove.SceneUpdate`). Open Foxglove, "Open connection", `ws://HOST:PORT`.

use anyhow::Context as _;
use foxglove::schemas::{FrameTransforms, LaserScan, SceneUpdate};
use foxglove::{Channel, ChannelBuilder, WebSocketServer, WebSocketServerHandle};
use qftr_scenarios::formats::track_mcap::{TrackFrame, track_messages};

use super::detector::LiveOutput;
use super::{Arrival, Sink};

/// The live Foxglove server and its channels.
pub struct FoxgloveView {
    // The server holds its context weakly: it lives as long as the view.
    _context: std::sync::Arc<foxglove::Context>,
    server: WebSocketServerHandle,
    scans: Vec<Channel<LaserScan>>,
    tf: Channel<FrameTransforms>,
    tracks: Channel<SceneUpdate>,
}

impl FoxgloveView {
    /// Serves `lasers` lasers' channels on `host:port` (port 0: any free one).
    pub fn start(host: &str, port: u16, lasers: usize) -> anyhow::Result<Self> {
        let ctx = foxglove::Context::new();
        let scans = (0..lasers.max(1))
            .map(|k| {
                ChannelBuilder::new(format!("/laser/{k}"))
                    .context(&ctx)
                    .build::<LaserScan>()
            })
            .collect();
        let tf = ChannelBuilder::new("/tf")
            .context(&ctx)
            .build::<FrameTransforms>();
        let tracks = ChannelBuilder::new("/tracks")
            .context(&ctx)
            .build::<SceneUpdate>();
        let server = WebSocketServer::new()
            .name("qftr live")
            .bind(host, port)
            .context(&ctx)
            .start_blocking()
            .with_context(|| format!("serving Foxglove on {host}:{port}"))?;
        Ok(Self {
            _context: ctx,
            server,
            scans,
            tf,
            tracks,
        })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.server.port()
    }
}

impl Sink for FoxgloveView {
    fn publish(&mut self, a: &Arrival, out: &LiveOutput) -> anyhow::Result<()> {
        for ((m, t), pose) in out.detections.iter().zip(&out.tracks).zip(&out.laser_poses) {
            let Some(scan) = a.scans.iter().find(|s| s.laser == m.laser) else {
                continue;
            };
            let Some(channel) = self.scans.get(m.laser) else {
                continue;
            };
            let marks = crate::cmd::track::marks(&t.tracks);
            let msgs = track_messages(&TrackFrame {
                scan,
                laser_pose: *pose,
                tracks: &marks,
            });
            channel.log(&msgs.scan);
            self.tf.log(&msgs.tf);
            self.tracks.log(&msgs.tracks);
        }
        Ok(())
    }
}
