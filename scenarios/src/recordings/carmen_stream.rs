//! CARMEN logs read line by line, for logs larger than memory (`qftr detect` on a log of
//! gigabytes): the same messages, errors and line numbers as [`crate::recordings::carmen::parse_log`]
//! (which parses each line here), in bounded memory: one line at a time, and no line longer
//! than [`MAX_LINE_BYTES`].

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::recordings::carmen::{CarmenError, ReadOptions, parse_log};
use crate::recordings::log::{Instant, LaserMessage, OdomMessage, TruePosMessage};

/// The longest line read (a garbled file without newlines must not fill memory). A scan of
/// [`crate::recordings::carmen::MAX_READINGS`] readings in 20 characters each fits well within it.
pub const MAX_LINE_BYTES: usize = 8 << 20;

/// One message of a log.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// A `ROBOTLASERk`, `FLASER` or `RLASER` line.
    Laser(LaserMessage),
    /// An `ODOM` line.
    Odom(OdomMessage),
    /// A `TRUEPOS` line.
    TruePos(TruePosMessage),
}

/// The messages of a CARMEN log, read one line at a time.
pub struct CarmenStream<R> {
    reader: R,
    file: String,
    opts: ReadOptions,
    line: usize,
    buf: Vec<u8>,
    done: bool,
    /// Comment and blank lines so far.
    pub comments: usize,
    /// Lines of unknown message types so far, by type.
    pub skipped: BTreeMap<String, usize>,
}

impl CarmenStream<BufReader<std::fs::File>> {
    /// Opens `path` (named so in errors).
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, CarmenError> {
        let file = path.display().to_string();
        let f = std::fs::File::open(path).map_err(|source| CarmenError::Io {
            file: file.clone(),
            source,
        })?;
        Ok(Self::new(BufReader::with_capacity(1 << 20, f), &file, opts))
    }
}

impl<R: BufRead> CarmenStream<R> {
    /// Reads the log from `reader`; `file` names it in errors.
    pub fn new(reader: R, file: &str, opts: &ReadOptions) -> Self {
        Self {
            reader,
            file: file.to_string(),
            opts: opts.clone(),
            line: 0,
            buf: Vec::new(),
            done: false,
            comments: 0,
            skipped: BTreeMap::new(),
        }
    }

    /// One line saying what was skipped (as [`crate::recordings::log::LaserLog::skipped_summary`]).
    pub fn skipped_summary(&self) -> Option<String> {
        let log = crate::recordings::log::LaserLog {
            skipped: self.skipped.clone(),
            ..Default::default()
        };
        log.skipped_summary()
    }

    fn read_line(&mut self) -> Result<bool, CarmenError> {
        self.buf.clear();
        let n = (&mut self.reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut self.buf)
            .map_err(|source| CarmenError::Io {
                file: self.file.clone(),
                source,
            })?;
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        if self.buf.len() > MAX_LINE_BYTES && self.buf.last() != Some(&b'\n') {
            return Err(CarmenError::Malformed {
                file: self.file.clone(),
                line: self.line,
                message: "line".into(),
                field: "length".into(),
                reason: format!("longer than {MAX_LINE_BYTES} bytes (not a CARMEN log?)"),
            });
        }
        Ok(true)
    }

    fn next_message(&mut self) -> Result<Option<Message>, CarmenError> {
        while self.read_line()? {
            let text = String::from_utf8_lossy(&self.buf);
            let one = parse_log(&text, &self.file, &self.opts).map_err(|e| match e {
                CarmenError::Malformed {
                    file,
                    message,
                    field,
                    reason,
                    ..
                } => CarmenError::Malformed {
                    file,
                    line: self.line,
                    message,
                    field,
                    reason,
                },
                other => other,
            })?;
            self.comments += one.comments;
            for (k, n) in one.skipped {
                *self.skipped.entry(k).or_default() += n;
            }
            let line = self.line;
            if let Some(mut m) = one.lasers.into_iter().next() {
                m.line = line;
                return Ok(Some(Message::Laser(m)));
            }
            if let Some(mut m) = one.odom.into_iter().next() {
                m.line = line;
                return Ok(Some(Message::Odom(m)));
            }
            if let Some(mut m) = one.truepos.into_iter().next() {
                m.line = line;
                return Ok(Some(Message::TruePos(m)));
            }
        }
        Ok(None)
    }
}

impl<R: BufRead> Iterator for CarmenStream<R> {
    type Item = Result<Message, CarmenError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let r = self.next_message().transpose();
        if !matches!(r, Some(Ok(_))) {
            self.done = true;
        }
        r
    }
}

/// The laser messages of a stream grouped into instants as
/// [`crate::recordings::log::LaserLog::instants`] groups them (consecutive messages sharing a
/// timestamp, one per laser), each with the 1-based line of its first message.
pub struct InstantStream<R> {
    messages: CarmenStream<R>,
    pending: Option<LaserMessage>,
    next_index: usize,
}

impl<R: BufRead> InstantStream<R> {
    /// Groups the laser messages of `messages`.
    pub fn new(messages: CarmenStream<R>) -> Self {
        Self {
            messages,
            pending: None,
            next_index: 0,
        }
    }

    /// The message stream (its counts of comments and skipped lines).
    pub fn messages(&self) -> &CarmenStream<R> {
        &self.messages
    }

    /// Laser messages read so far.
    pub fn laser_messages(&self) -> usize {
        self.next_index + usize::from(self.pending.is_some())
    }

    fn next_laser(&mut self) -> Result<Option<LaserMessage>, CarmenError> {
        if let Some(m) = self.pending.take() {
            return Ok(Some(m));
        }
        for m in self.messages.by_ref() {
            if let Message::Laser(l) = m? {
                return Ok(Some(l));
            }
        }
        Ok(None)
    }
}

impl<R: BufRead> Iterator for InstantStream<R> {
    type Item = Result<(Instant, usize), CarmenError>;

    fn next(&mut self) -> Option<Self::Item> {
        let first = match self.next_laser() {
            Ok(Some(m)) => m,
            Ok(None) => return None,
            Err(e) => return Some(Err(e)),
        };
        let line = first.line;
        let mut inst = Instant {
            scans: vec![first.scan],
            odom: first.robot_pose,
            first_message: self.next_index,
        };
        self.next_index += 1;
        loop {
            match self.next_laser() {
                Ok(Some(m)) => {
                    if inst.scans.last().map(|s| s.timestamp) == Some(m.scan.timestamp)
                        && !inst.scans.iter().any(|s| s.laser == m.laser)
                    {
                        inst.scans.push(m.scan);
                        self.next_index += 1;
                    } else {
                        self.pending = Some(m);
                        break;
                    }
                }
                Ok(None) => break,
                Err(e) => return Some(Err(e)),
            }
        }
        Some(Ok((inst, line)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recordings::log::LaserLog;

    fn shared_log() -> Option<std::path::PathBuf> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/data/real/leigh-moving-1/scans.clf");
        p.is_file().then_some(p)
    }

    fn stream(text: &str) -> CarmenStream<&[u8]> {
        CarmenStream::new(text.as_bytes(), "t.clf", &ReadOptions::default())
    }

    const LOG: &str = "# comment\n\
        ODOM 0 0 0 0 0 0 1.0 h 1.0\n\
        ROBOTLASER1 0 -1.5707963 3.1415926 1.5707963 8 0.01 0 3 1 2 3 0 0.2 0 0 0 0 0 0 0 0 0 0 1.0 h 1.0\n\
        ROBOTLASER2 0 -1.5707963 3.1415926 1.5707963 8 0.01 0 3 1 2 3 0 -0.2 0 3.14 0 0 0 0 0 0 0 0 1.0 h 1.0\n\
        FOO 1 2\n\
        \n\
        ROBOTLASER1 0 -1.5707963 3.1415926 1.5707963 8 0.01 0 3 1 2 3 0 0.2 0 0 0 0 0 0 0 0 0 0 1.1 h 1.1\r\n\
        TRUEPOS 0 0 0 0 0 0 1.1 h 1.1\n";

    #[test]
    fn the_stream_gives_the_whole_file_readers_messages_and_instants() {
        let whole = parse_log(LOG, "t.clf", &ReadOptions::default()).unwrap();
        let mut s = stream(LOG);
        let mut log = LaserLog::default();
        for m in s.by_ref() {
            match m.unwrap() {
                Message::Laser(l) => log.lasers.push(l),
                Message::Odom(o) => log.odom.push(o),
                Message::TruePos(t) => log.truepos.push(t),
            }
        }
        log.comments = s.comments;
        log.skipped = s.skipped.clone();
        assert_eq!(log, whole);
        assert_eq!(s.skipped_summary(), whole.skipped_summary());
        let instants: Vec<(Instant, usize)> = InstantStream::new(stream(LOG))
            .map(Result::unwrap)
            .collect();
        assert_eq!(
            instants.iter().map(|(i, _)| i.clone()).collect::<Vec<_>>(),
            whole.instants()
        );
        assert_eq!(instants.iter().map(|(_, l)| *l).collect::<Vec<_>>(), [3, 7]);
    }

    #[test]
    fn errors_name_the_line_of_the_file() {
        let bad = LOG.replace("1 2 3 0 -0.2", "1 x 3 0 -0.2");
        let whole = parse_log(&bad, "t.clf", &ReadOptions::default()).unwrap_err();
        let e = stream(&bad).find_map(Result::err).unwrap();
        assert_eq!(e.to_string(), whole.to_string());
        assert!(e.to_string().contains("t.clf:4:"), "{e}");
    }

    #[test]
    fn a_line_without_end_is_refused_not_read_into_memory() {
        let text = "9".repeat(MAX_LINE_BYTES + 10);
        let e = stream(&text).find_map(Result::err).unwrap();
        assert!(
            e.to_string().contains("t.clf:1: line field `length`"),
            "{e}"
        );
    }

    #[test]
    fn the_shared_recording_streams_as_it_reads_whole() {
        let Some(p) = shared_log() else { return };
        let whole = crate::recordings::carmen::read_log(&p).unwrap();
        let s = CarmenStream::open(&p, &ReadOptions::default()).unwrap();
        let instants: Vec<Instant> = InstantStream::new(s).map(|r| r.unwrap().0).collect();
        assert_eq!(instants, whole.instants());
    }
}
