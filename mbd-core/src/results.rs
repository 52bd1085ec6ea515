//! Named result channels, written as the run goes (a failed run keeps what it computed).

use std::io::Write;

/// Receives the channel names once, then one row of values per output time.
pub trait ResultSink {
    /// Called once before the first row.
    fn begin(&mut self, channels: &[String]) -> std::io::Result<()>;
    /// One row, in the order of the channel names.
    fn record(&mut self, values: &[f64]) -> std::io::Result<()>;
    /// Called once at the end of the run, also when the run fails.
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Rows kept in memory.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Channel names.
    pub channels: Vec<String>,
    /// One row per output time.
    pub rows: Vec<Vec<f64>>,
}

impl History {
    /// The time series of channel `name`, if it exists.
    pub fn channel(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.channels.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

impl ResultSink for History {
    fn begin(&mut self, channels: &[String]) -> std::io::Result<()> {
        self.channels = channels.to_vec();
        Ok(())
    }
    fn record(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.rows.push(values.to_vec());
        Ok(())
    }
}

/// CSV output: a header of channel names, then one line per output time, flushed after every
/// row so that the file is complete up to the last output time whatever happens next.
pub struct CsvSink<W: Write> {
    writer: csv::Writer<W>,
}

impl CsvSink<std::fs::File> {
    /// Create (or truncate) the file at `path`.
    pub fn create(path: impl AsRef<std::path::Path>) -> std::io::Result<Self> {
        Ok(CsvSink {
            writer: csv::Writer::from_writer(std::fs::File::create(path)?),
        })
    }
}

impl<W: Write> CsvSink<W> {
    /// CSV into any writer.
    pub fn new(w: W) -> Self {
        CsvSink {
            writer: csv::Writer::from_writer(w),
        }
    }
    /// The inner writer (after [`ResultSink::finish`]).
    pub fn into_inner(self) -> Result<W, std::io::Error> {
        self.writer.into_inner().map_err(|e| e.into_error())
    }
}

impl<W: Write> ResultSink for CsvSink<W> {
    fn begin(&mut self, channels: &[String]) -> std::io::Result<()> {
        self.writer.write_record(channels)?;
        self.writer.flush()
    }
    fn record(&mut self, values: &[f64]) -> std::io::Result<()> {
        // `{:e}` prints the shortest representation that reads back to the same f64.
        self.writer
            .write_record(values.iter().map(|v| format!("{v:e}")))?;
        self.writer.flush()
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_sink_writes_header_and_rows() {
        let mut s = CsvSink::new(Vec::new());
        s.begin(&["time".into(), "crank.x".into()]).unwrap();
        s.record(&[0.0, 1.5]).unwrap();
        s.record(&[0.1, -2.25e-3]).unwrap();
        s.finish().unwrap();
        let text = String::from_utf8(s.into_inner().unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines, ["time,crank.x", "0e0,1.5e0", "1e-1,-2.25e-3"]);
    }

    #[test]
    fn history_returns_channels_by_name() {
        let mut h = History::default();
        h.begin(&["time".into(), "a".into()]).unwrap();
        h.record(&[0.0, 1.0]).unwrap();
        h.record(&[1.0, 2.0]).unwrap();
        assert_eq!(h.channel("a").unwrap(), vec![1.0, 2.0]);
        assert!(h.channel("b").is_none());
    }
}
