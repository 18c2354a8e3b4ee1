//! A subscription that lives on a thread of its own while someone attends to its topic: the
//! thread waits on the subscription's stream (no polling) and hands each message to a sink;
//! dropping the feed ends the thread and the subscription with it, so the robot stops sending.
use std::thread::{self, JoinHandle};

use futures::channel::oneshot;
use futures::executor::block_on;
use futures::future::{Either, select};
use futures::{StreamExt, pin_mut};
use ros2_client::dds::Subscription;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

pub(super) struct Feed {
    stop: Option<oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Feed {
    /// Hands every message of `subscription` to `sink`, and every sample that did not decode
    /// to `dropped`, until the feed is dropped.
    pub(super) fn start<M, S, D>(
        name: &str,
        subscription: Subscription<M>,
        mut sink: S,
        mut dropped: D,
    ) -> Result<Feed>
    where
        M: DeserializeOwned + Send + 'static,
        S: FnMut(M) + Send + 'static,
        D: FnMut() + Send + 'static,
    {
        let (tx, mut rx) = oneshot::channel::<()>();
        let thread = thread::Builder::new()
            .name(format!("dsh-ros2-{name}"))
            .spawn(move || {
                block_on(async move {
                    let stream = subscription.async_stream();
                    pin_mut!(stream);
                    loop {
                        match select(stream.next(), &mut rx).await {
                            Either::Left((Some(Ok((m, _))), _)) => sink(m),
                            Either::Left((Some(Err(_)), _)) => dropped(),
                            // The stream ended, or the feed was dropped.
                            Either::Left((None, _)) | Either::Right(_) => break,
                        }
                    }
                });
            })
            .map_err(|e| Error::Dds(format!("cannot start the {name} feed's thread: {e}")))?;
        Ok(Feed {
            stop: Some(tx),
            thread: Some(thread),
        })
    }
}

impl Drop for Feed {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            // The thread may have ended already (its stream ended): nothing to tell then.
            tx.send(()).ok();
        }
        if let Some(t) = self.thread.take() {
            t.join().ok();
        }
    }
}
