//! A writer thread for [`SeriesWriter`]: the run hands it captured frames through a
//! bounded channel and goes on stepping while the files are formatted, written and
//! fsynced. The channel holds [`QUEUE`] frames; when the writer falls that far behind,
//! `send` waits (so memory stays bounded). The first write error stops the thread; the
//! next `send` or `finish` returns it.

use std::sync::mpsc::{sync_channel, SyncSender};

/// What the run sends the writer thread.
enum Message {
    /// A frame to write to these formats.
    Frame(Box<(OwnedFrame, Formats)>),
    /// Answer on this channel once every frame before it is written.
    Flush(SyncSender<()>),
}
use std::thread::JoinHandle;

use super::capture::OwnedFrame;
use super::series::{Formats, SeriesWriter};
use super::OutputError;

/// Frames that may wait for the writer.
pub const QUEUE: usize = 2;

/// The handle of a running writer thread.
#[derive(Debug)]
pub struct BackgroundWriter {
    /// Frames to the thread (dropped to ask it to finish).
    tx: Option<SyncSender<Message>>,
    /// The thread; it returns (VTK frames, EnSight steps) or its first error.
    handle: Option<JoinHandle<Result<(usize, usize), OutputError>>>,
}

impl BackgroundWriter {
    /// Starts a thread that writes every frame it receives with `writer`.
    pub fn spawn(mut writer: SeriesWriter) -> Result<Self, OutputError> {
        let (tx, rx) = sync_channel::<Message>(QUEUE);
        let handle = std::thread::Builder::new()
            .name("powdersim-output".into())
            .spawn(move || {
                for message in rx {
                    match message {
                        Message::Frame(f) => writer.write(&f.0, f.1)?,
                        Message::Flush(ack) => {
                            let _ = ack.send(());
                        }
                    }
                }
                Ok(writer.counts())
            })
            .map_err(|e| {
                OutputError::invalid("the output writer thread", format!("cannot start it: {e}"))
            })?;
        Ok(BackgroundWriter {
            tx: Some(tx),
            handle: Some(handle),
        })
    }

    /// Queues a frame (waits while [`QUEUE`] frames are pending). Returns the writer's
    /// error if it has stopped on one.
    pub fn send(&mut self, frame: OwnedFrame, formats: Formats) -> Result<(), OutputError> {
        let sent = self
            .tx
            .as_ref()
            .is_some_and(|tx| tx.send(Message::Frame(Box::new((frame, formats)))).is_ok());
        if sent {
            Ok(())
        } else {
            self.finish().map(|_| ())?;
            Err(OutputError::invalid(
                "the output writer thread",
                "it has already finished",
            ))
        }
    }

    /// Waits until every frame queued so far is written (the thread goes on); returns
    /// the writer's error if it has stopped on one.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        let (ack, done) = sync_channel(1);
        let sent = self
            .tx
            .as_ref()
            .is_some_and(|tx| tx.send(Message::Flush(ack)).is_ok());
        if sent && done.recv().is_ok() {
            return Ok(());
        }
        self.finish().map(|_| ())?;
        Err(OutputError::invalid(
            "the output writer thread",
            "it has already finished",
        ))
    }

    /// Waits until every queued frame is written; returns (VTK frames, EnSight steps)
    /// or the first write error.
    pub fn finish(&mut self) -> Result<(usize, usize), OutputError> {
        self.tx = None;
        match self.handle.take() {
            None => Ok((0, 0)),
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(OutputError::invalid(
                    "the output writer thread",
                    "it panicked",
                ))
            }),
        }
    }
}

impl Drop for BackgroundWriter {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
