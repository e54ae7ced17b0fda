//! Who writes the robot's states: the bridge's view of DDS discovery, the one state writer it
//! follows, and a second or restarted writer as a safe stop.

use super::*;

impl Bridge {
    /// The writer states are taken from (the first one heard from), once one was heard.
    pub fn state_writer(&self) -> Option<Gid> {
        self.state_writer
    }

    /// Other participants' readers that DDS discovery knows on the DDS topic `dds_topic`.
    pub fn discovered_readers(&self, dds_topic: &str) -> usize {
        self.context
            .domain_participant()
            .discovered_readers()
            .iter()
            .filter(|r| r.subscription_topic_data.topic_name == dds_topic)
            .count()
    }

    /// Other participants' writers that DDS discovery knows on `topic`.
    pub fn discovered_writers(&self, topic: &str) -> Vec<Gid> {
        let dds_name = format!("rt/{}", topic.strip_prefix('/').unwrap_or(topic));
        self.context
            .domain_participant()
            .discovered_writers()
            .iter()
            .filter(|w| w.publication_topic_data.topic_name == dds_name)
            .map(|w| Gid::from(w.writer_proxy.remote_writer_guid))
            .collect()
    }

    /// `writer GID`, and where discovery gives them, the writer's unicast locators
    /// (`writer 01.0f.. at 192.168.1.20:7412`). Host and process names are not available:
    /// RustDDS parses the participant properties Cyclone DDS sends them in only with its
    /// `security` feature.
    pub fn describe_writer(&self, gid: Gid) -> String {
        let at: Vec<String> = self
            .context
            .domain_participant()
            .discovered_writers()
            .iter()
            .filter(|w| Gid::from(w.writer_proxy.remote_writer_guid) == gid)
            .flat_map(|w| w.writer_proxy.unicast_locator_list.clone())
            .filter(|l| l.is_udp())
            .map(|l| std::net::SocketAddr::from(l).to_string())
            .collect();
        if at.is_empty() {
            format!("writer {gid:?}")
        } else {
            format!("writer {gid:?} at {}", at.join(", "))
        }
    }

    /// One writer on the state topic (as discovery knows it) and none but the bridge's own on
    /// the command topics; else the error naming both writers.
    pub fn check_writers(&mut self) -> Result<(), Diagnostic> {
        let state_topic = self.config.state_topic.clone();
        let writers = self.discovered_writers(&state_topic);
        if writers.len() > 1 {
            let first = self.state_writer.unwrap_or(writers[0]);
            let other = writers
                .iter()
                .find(|w| **w != first)
                .copied()
                .unwrap_or(writers[1]);
            return Err(Diagnostic::error(
                SECOND_WRITER,
                format!(
                    "{} writers publish on `{state_topic}`: {} and {}",
                    writers.len(),
                    self.describe_writer(first),
                    self.describe_writer(other)
                ),
            )
            .with_help("only one robot may publish the state topic: stop the other publisher (a second robot, simulator or `ros2 bag play`), or use another DDS domain"));
        }
        for w in self.wrenches.iter().flatten() {
            let writers = self.discovered_writers(&w.topic);
            if writers.len() > 1 {
                return Err(Diagnostic::error(
                    SECOND_WRITER,
                    format!(
                        "{} writers publish on `{}`: {} and {}",
                        writers.len(),
                        w.topic,
                        self.describe_writer(writers[0]),
                        self.describe_writer(writers[1])
                    ),
                )
                .with_help("only one sensor may publish an arm's wrench topic: stop the other publisher, or use another DDS domain"));
            }
        }
        let outs: Vec<(String, Gid)> = match &self.commands {
            Commands::Effort(outs) => outs
                .iter()
                .map(|c| (c.topic.clone(), c.publisher.gid()))
                .collect(),
            Commands::Baxter(outs) => outs
                .iter()
                .map(|c| (c.topic.clone(), c.publisher.gid()))
                .collect(),
        };
        for (topic, own) in outs {
            if let Some(other) = self
                .discovered_writers(&topic)
                .into_iter()
                .find(|w| *w != own)
            {
                return Err(Diagnostic::error(
                    SECOND_WRITER,
                    format!(
                        "a second commander publishes on `{topic}`: {}, besides this bridge's writer {own:?}",
                        self.describe_writer(other)
                    ),
                )
                .with_help("only one controller may command the robot: stop the other one (another `imp run`, a ros2_control controller's own publisher), or use another DDS domain"));
            }
        }
        Ok(())
    }

    /// When the first state writer is gone from discovery and another one is there (a driver
    /// restarted slower than the watchdog), the error that says so.
    pub(super) fn restart_diagnostic(&self) -> Option<Diagnostic> {
        let first = self.state_writer?;
        let writers = self.discovered_writers(&self.config.state_topic);
        if writers.contains(&first) {
            return None;
        }
        let new = writers.into_iter().next()?;
        Some(self.restarted(first, new))
    }

    fn restarted(&self, first: Gid, new: Gid) -> Diagnostic {
        Diagnostic::error(
            ROBOT_RESTARTED,
            format!(
                "the robot's state writer on `{}` changed mid-run: states came from {first:?}, which is gone, and now from {}; the robot was held in the safe state and the run stopped",
                self.config.state_topic,
                self.describe_writer(new)
            ),
        )
        .with_help("the robot driver or simulator was restarted (a new DDS writer): check why, bring the robot to rest, and start a new run")
    }

    /// Latches the first writer of the state topic; a sample from any other writer is the
    /// error (the sample is not used).
    pub(super) fn check_state_writer(&mut self, info: &MessageInfo) -> Option<Diagnostic> {
        let gid = info.publisher_gid();
        match self.state_writer {
            None => {
                self.state_writer = Some(gid);
                None
            }
            Some(first) if first == gid => None,
            Some(first)
                if !self
                    .discovered_writers(&self.config.state_topic)
                    .contains(&first) =>
            {
                // The first writer is gone and another one speaks: the robot's driver (or
                // simulator) was restarted. Its state need not continue the old one's.
                self.stats.num_foreign_state_samples += 1;
                Some(self.restarted(first, gid))
            }
            Some(first) => {
                self.stats.num_foreign_state_samples += 1;
                Some(
                Diagnostic::error(
                    SECOND_WRITER,
                    format!(
                        "a second writer publishes on `{}`: states come from {}, and {} sent one too",
                        self.config.state_topic,
                        self.describe_writer(first),
                        self.describe_writer(gid)
                    ),
                )
                .with_help("only one robot may publish the state topic: stop the other publisher (a second robot, simulator or `ros2 bag play`), or use another DDS domain, or DDS Security (--keystore)"),
            )
            }
        }
    }
}
