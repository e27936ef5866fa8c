//! One recording held in memory and written as one `.rrd` file at its end.
//!
//! A `RecordingStream` starts a batcher, a forwarding and a file-writer
//! thread, and its flush and close wait on each in turn. A
//! bench writes hundreds of short recordings from busy rayon workers,
//! where each of those waits lasts until a core is free (the cost is
//! measured in BENCHMARKS.md, "The report page and recordings"). An
//! episode's log is small, so it is built here as the SDK builds it, with
//! the SDK's own store info, chunks and encoder, on the caller's thread.

use std::path::Path;

use rerun::external::re_log_encoding::Encoder;
use rerun::external::re_log_types::SetStoreInfo;
use rerun::log::{Chunk, ChunkComponents, ChunkId, ChunkResult, LogMsg, RowId};
use rerun::time::TimeCell;
use rerun::{
    AsComponents, EntityPath, RecordingStreamBuilder, SerializedComponentColumn, StoreId,
    TimeColumn, TimePoint,
};

/// A recording's messages in the order a viewer reads them.
pub(super) struct Rrd {
    store: StoreId,
    messages: Vec<LogMsg>,
    /// The timeline and time that [`Rrd::log`] stamps rows with.
    timeline: &'static str,
    now: TimePoint,
    /// The first error, reported when the file is written.
    error: Option<String>,
}

impl Rrd {
    /// A recording of application `app` called `name`, on `timeline`.
    pub fn new(app: &'static str, name: String, timeline: &'static str) -> Self {
        let (_, info, properties, ..) = RecordingStreamBuilder::new(app)
            .recording_name(name)
            .into_args();
        let mut rrd = Rrd {
            store: info.store_id.clone(),
            messages: vec![LogMsg::SetStoreInfo(SetStoreInfo {
                row_id: *RowId::new(),
                info,
            })],
            timeline,
            now: TimePoint::default(),
            error: None,
        };
        if let Some(p) = properties {
            let chunk = Chunk::builder(EntityPath::properties())
                .with_archetype(RowId::new(), TimePoint::default(), &p)
                .build();
            rrd.push(chunk);
        }
        rrd
    }

    /// Rows logged from now on are at `secs` on the timeline.
    pub fn set_time(&mut self, secs: f64) {
        let cell = TimeCell::from_duration_nanos((secs * 1e9).round() as i64);
        self.now = TimePoint::from_iter([(self.timeline, cell)]);
    }

    /// Logs `what` at `entity`, now or (`fixed`) on every timeline.
    pub fn log(&mut self, entity: &str, what: &dyn AsComponents, fixed: bool) {
        let time = if fixed {
            TimePoint::default()
        } else {
            self.now.clone()
        };
        let chunk = Chunk::builder(EntityPath::from(entity))
            .with_archetype(RowId::new(), time, what)
            .build();
        self.push(chunk);
    }

    /// Logs `columns` at `entity`, one row per time of `time`.
    pub fn columns(
        &mut self,
        entity: &str,
        time: TimeColumn,
        columns: impl IntoIterator<Item = SerializedComponentColumn>,
    ) {
        let timelines = std::iter::once((*time.timeline().name(), time)).collect();
        let components: ChunkComponents = columns.into_iter().collect();
        let chunk = Chunk::from_auto_row_ids(
            ChunkId::new(),
            EntityPath::from(entity),
            timelines,
            components,
        );
        self.push(chunk);
    }

    /// Keeps `e` as the recording's error if it is the first.
    pub fn fail(&mut self, e: impl std::fmt::Display) {
        self.error.get_or_insert_with(|| e.to_string());
    }

    fn push(&mut self, chunk: ChunkResult<Chunk>) {
        match chunk.and_then(|c| c.to_arrow_msg()) {
            Ok(m) => self.messages.push(LogMsg::ArrowMsg(self.store.clone(), m)),
            Err(e) => self.fail(e),
        }
    }

    /// Writes the recording to `path` (compressed, as the SDK's file sink
    /// writes it); the first error logging or writing it.
    pub fn write(self, path: &Path) -> Result<(), String> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let bytes = Encoder::encode(self.messages.iter().map(Ok)).map_err(|e| e.to_string())?;
        std::fs::write(path, bytes).map_err(|e| e.to_string())
    }
}
