//! Distributed evaluation, independent of how messages travel: how a batch of tasks is
//! split among workers, the messages they exchange, the master's [`DistributedEvaluator`]
//! and the worker loop [`serve`].
//!
//! A transport (MPI in the `atta` binary, in-process channels in the tests) only moves
//! messages — vectors of `u64` words — between the master and remote workers numbered
//! `1..=n` (worker 0 is the master itself, which evaluates its share with its own
//! evaluator). Everything that decides results lives here and is tested without MPI.
//! Results are bit-identical to a local evaluation because a fitness depends only on
//! (genome, [`EvalKey`]) and the fitness function's identity ([`FitnessId`]), and genes
//! and fitnesses travel as raw IEEE-754 bits.
//!
//! Protocol (every message is a `u64` vector whose first word is its kind):
//!
//! | message | direction | words |
//! |---|---|---|
//! | hello | worker → master, once | kind, [`PROTOCOL`], threads, configuration fingerprint |
//! | batch | master → worker | kind, function, seed, n, then per task: run, generation, individual, trial, genome length, genes |
//! | fitness | worker → master, one per batch | kind, n, evaluation seconds (bits), fitness bits × n |
//! | stop | master → worker | kind |
//!
//! A batch of `n` tasks is split into one contiguous range per worker ([`split`]),
//! proportional to each worker's measured speed: its threads times its evaluation rate per
//! thread in the previous batches (a smoothed average of tasks per second, which each
//! worker reports with its fitnesses), so a slower or busier node gets fewer tasks. A
//! worker gets at most one message per batch and answers it with one message, so the
//! exchange needs no sequence numbers.
//!
//! This module never does IO. Timing decides only who evaluates which task (the split and
//! [`idle_pause`], a transport's polling interval), never a result.

use std::ops::Range;
use std::time::{Duration, Instant};

use crate::evaluator::{evaluate_on, EvalError, EvalKey, Evaluator, FitnessFn, Task};
use crate::genome::Genome;

/// Version of the message format; a worker speaking another one is refused.
pub const PROTOCOL: u64 = 1;

const MAGIC: u64 = 0x6174_7461_0000_0000; // "atta"
const HELLO: u64 = MAGIC | 1;
const BATCH: u64 = MAGIC | 2;
const FITNESS: u64 = MAGIC | 3;
const STOP: u64 = MAGIC | 4;

/// Which fitness function a batch is for, in the caller's numbering (atta: behaviour index
/// and master seed). A worker maps it back to the same fitness function as the master's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FitnessId {
    /// Which function (e.g. a behaviour index).
    pub function: u64,
    /// Its master seed.
    pub seed: u64,
}

/// A worker's first message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// Its [`PROTOCOL`] version.
    pub protocol: u64,
    /// Threads it evaluates with.
    pub threads: u64,
    /// Fingerprint of its configuration ([`fingerprint`]); must equal the master's.
    pub fingerprint: u64,
}

/// A decoded batch: the tasks a worker is to evaluate.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    /// The fitness function.
    pub fitness: FitnessId,
    /// Evaluation keys, in task order.
    pub keys: Vec<EvalKey>,
    /// Genomes, in task order.
    pub genomes: Vec<Genome>,
}

impl Batch {
    /// The batch's tasks (borrowing its genomes).
    pub fn tasks(&self) -> Vec<Task<'_>> {
        self.genomes
            .iter()
            .zip(&self.keys)
            .map(|(genome, &key)| Task { genome, key })
            .collect()
    }
}

/// Any message of the protocol.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// Worker → master, once at start.
    Hello(Hello),
    /// Master → worker: tasks to evaluate.
    Batch(Batch),
    /// Worker → master: the fitnesses of the last batch, in its task order, and the wall
    /// time their evaluation took (for the split of later batches).
    Fitness {
        /// Fitnesses in task order.
        values: Vec<f64>,
        /// Seconds spent evaluating.
        seconds: f64,
    },
    /// Master → worker: no more batches; leave the worker loop.
    Stop,
}

/// A message that cannot be decoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// Empty message or unknown kind word.
    #[error("unknown message kind {0:#x}")]
    UnknownKind(u64),
    /// The message ends before its declared content.
    #[error("truncated {0} message")]
    Truncated(&'static str),
    /// Words after the declared content.
    #[error("{0} message has {1} extra words")]
    Trailing(&'static str, usize),
}

/// Encodes a batch of `tasks` for fitness function `fitness` without copying the genomes
/// into a [`Batch`] first.
pub fn encode_batch(fitness: FitnessId, tasks: &[Task<'_>]) -> Vec<u64> {
    let genes: usize = tasks.iter().map(|t| t.genome.len()).sum();
    let mut w = Vec::with_capacity(4 + 5 * tasks.len() + genes);
    w.extend([BATCH, fitness.function, fitness.seed, tasks.len() as u64]);
    for t in tasks {
        let k = t.key;
        w.extend([
            k.run,
            k.generation,
            k.individual,
            k.trial,
            t.genome.len() as u64,
        ]);
        w.extend(t.genome.0.iter().map(|g| g.to_bits()));
    }
    w
}

impl Message {
    /// The message as words.
    pub fn encode(&self) -> Vec<u64> {
        match self {
            Message::Hello(h) => vec![HELLO, h.protocol, h.threads, h.fingerprint],
            Message::Batch(b) => encode_batch(b.fitness, &b.tasks()),
            Message::Fitness { values, seconds } => {
                let mut w = Vec::with_capacity(3 + values.len());
                w.extend([FITNESS, values.len() as u64, seconds.to_bits()]);
                w.extend(values.iter().map(|x| x.to_bits()));
                w
            }
            Message::Stop => vec![STOP],
        }
    }

    /// Decodes words made by [`Message::encode`] (or [`encode_batch`]).
    pub fn decode(words: &[u64]) -> Result<Message, ProtocolError> {
        let kind = words.first().copied().unwrap_or(0);
        let mut r = Reader { words, at: 1 };
        let msg = match kind {
            HELLO => {
                let name = "hello";
                Message::Hello(Hello {
                    protocol: r.word(name)?,
                    threads: r.word(name)?,
                    fingerprint: r.word(name)?,
                })
            }
            BATCH => {
                let name = "batch";
                let fitness = FitnessId {
                    function: r.word(name)?,
                    seed: r.word(name)?,
                };
                let n = r.count(name, 5)?;
                let mut keys = Vec::with_capacity(n);
                let mut genomes = Vec::with_capacity(n);
                for _ in 0..n {
                    keys.push(EvalKey {
                        run: r.word(name)?,
                        generation: r.word(name)?,
                        individual: r.word(name)?,
                        trial: r.word(name)?,
                    });
                    let len = r.count(name, 1)?;
                    let genes = r.take(name, len)?;
                    genomes.push(Genome(genes.iter().map(|&b| f64::from_bits(b)).collect()));
                }
                Message::Batch(Batch {
                    fitness,
                    keys,
                    genomes,
                })
            }
            FITNESS => {
                let name = "fitness";
                let n = r.word(name)?;
                let seconds = f64::from_bits(r.word(name)?);
                let left = (r.words.len() - r.at) as u64;
                if n > left {
                    return Err(ProtocolError::Truncated(name));
                }
                let f = r.take(name, n as usize)?;
                Message::Fitness {
                    values: f.iter().map(|&b| f64::from_bits(b)).collect(),
                    seconds,
                }
            }
            STOP => Message::Stop,
            other => return Err(ProtocolError::UnknownKind(other)),
        };
        let name = match msg {
            Message::Hello(_) => "hello",
            Message::Batch(_) => "batch",
            Message::Fitness { .. } => "fitness",
            Message::Stop => "stop",
        };
        match words.len() - r.at {
            0 => Ok(msg),
            extra => Err(ProtocolError::Trailing(name, extra)),
        }
    }
}

/// Bounds-checked reading of a message's words.
struct Reader<'a> {
    words: &'a [u64],
    at: usize,
}

impl<'a> Reader<'a> {
    fn word(&mut self, name: &'static str) -> Result<u64, ProtocolError> {
        let w = *self
            .words
            .get(self.at)
            .ok_or(ProtocolError::Truncated(name))?;
        self.at += 1;
        Ok(w)
    }

    /// A count of items of at least `min_words` words each that must fit in the rest of
    /// the message (so a corrupt count cannot make us allocate without bound).
    fn count(&mut self, name: &'static str, min_words: usize) -> Result<usize, ProtocolError> {
        let n = self.word(name)?;
        let left = (self.words.len() - self.at) as u64;
        if n.saturating_mul(min_words as u64) > left {
            return Err(ProtocolError::Truncated(name));
        }
        Ok(n as usize)
    }

    fn take(&mut self, name: &'static str, n: usize) -> Result<&'a [u64], ProtocolError> {
        let end = self
            .at
            .checked_add(n)
            .ok_or(ProtocolError::Truncated(name))?;
        let s = self
            .words
            .get(self.at..end)
            .ok_or(ProtocolError::Truncated(name))?;
        self.at = end;
        Ok(s)
    }
}

/// A stable 64-bit fingerprint (FNV-1a) of a configuration's text, so the master can check
/// that every worker builds the same fitness functions.
pub fn fingerprint(bytes: &[u8]) -> u64 {
    crate::seed::fnv1a(bytes.iter().copied())
}

/// Contiguous task ranges for `n` tasks, one per worker, proportional to `weights` (worker
/// 0 first). Boundaries are `n·Wₖ/W` rounded to the nearest task, with `Wₖ` the weight of
/// the workers before `k`, so every share is within one task of exact and the ranges cover
/// `0..n` in order. Weights that are not positive and finite count as 0; if none is
/// positive, all count as equal.
pub fn split(n: usize, weights: &[f64]) -> Vec<Range<usize>> {
    let usable = |w: f64| if w.is_finite() && w > 0.0 { w } else { 0.0 };
    let equal = weights.iter().all(|&w| usable(w) == 0.0);
    let weight = |w: f64| if equal { 1.0 } else { usable(w) };
    let total: f64 = weights.iter().map(|&w| weight(w)).sum();
    let mut before = 0.0;
    let mut start = 0usize;
    let last = weights.len().saturating_sub(1);
    weights
        .iter()
        .enumerate()
        .map(|(k, &w)| {
            before += weight(w);
            let end = if k == last {
                n
            } else {
                ((n as f64 * before / total).round() as usize).clamp(start, n)
            };
            let r = start..end;
            start = end;
            r
        })
        .collect()
}

/// Smoothing of the measured evaluation rates: the weight of the newest batch.
const RATE_SMOOTHING: f64 = 0.5;

/// How long a transport should sleep before polling again for a message after waiting
/// `waited` so far: 50 µs for the first 100 ms (a generation's hand-over costs little),
/// then 1 ms, and 10 ms after 10 s (an idle worker, e.g. during post-evaluation, costs
/// almost no CPU). Blocking MPI receives would instead busy-poll a core.
pub fn idle_pause(waited: Duration) -> Duration {
    if waited < Duration::from_millis(100) {
        Duration::from_micros(50)
    } else if waited < Duration::from_secs(10) {
        Duration::from_millis(1)
    } else {
        Duration::from_millis(10)
    }
}

/// A transport failure, with what the transport knows about it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct TransportError(pub String);

/// The master's side of a transport: talks to remote workers `1..=workers()`.
pub trait Transport {
    /// Number of remote workers.
    fn workers(&self) -> usize;
    /// Sends each `(worker, message)`; returns once every message is handed over (the
    /// buffers may then be dropped).
    fn send(&mut self, messages: &[(usize, Vec<u64>)]) -> Result<(), TransportError>;
    /// Waits for the next message from any worker: `(worker, words)`.
    fn receive(&mut self) -> Result<(usize, Vec<u64>), TransportError>;
}

/// A worker's side of a transport: talks to the master only.
pub trait WorkerTransport {
    /// Waits for the next message from the master.
    fn receive(&mut self) -> Result<Vec<u64>, TransportError>;
    /// Sends a message to the master.
    fn send(&mut self, message: &[u64]) -> Result<(), TransportError>;
}

fn worker_error(worker: usize, message: impl ToString) -> EvalError {
    EvalError::Worker {
        worker,
        message: message.to_string(),
    }
}

/// The remote workers as the master sees them: connected, checked, with their thread
/// counts. Send them [`Message::Stop`] with [`Workers::stop`] when done.
pub struct Workers<T> {
    transport: T,
    threads: Vec<usize>,
    /// Smoothed tasks per second per thread of worker `k` (index `k`, 0 = the master's
    /// local evaluator); `None` until measured.
    rates: Vec<Option<f64>>,
    stopped: bool,
}

impl<T: Transport> Workers<T> {
    /// Waits for every worker's hello and checks its protocol version and configuration
    /// `fingerprint`. On a mismatch the workers are stopped and the error names the
    /// first offending worker.
    pub fn connect(transport: T, fingerprint: u64) -> Result<Self, EvalError> {
        let n = transport.workers();
        let mut w = Workers {
            transport,
            threads: vec![0; n],
            rates: vec![None; n + 1],
            stopped: false,
        };
        let mut seen = vec![false; n];
        let mut problem = None;
        for _ in 0..n {
            let (from, words) = w.transport.receive().map_err(|e| worker_error(0, e))?;
            let Some(slot) = from.checked_sub(1).filter(|&i| i < n && !seen[i]) else {
                problem.get_or_insert(worker_error(from, "unexpected hello"));
                continue;
            };
            seen[slot] = true;
            match Message::decode(&words) {
                Ok(Message::Hello(h)) if h.protocol != PROTOCOL => {
                    problem.get_or_insert(worker_error(
                        from,
                        format!(
                            "speaks protocol {}, this master {PROTOCOL} (different atta builds?)",
                            h.protocol
                        ),
                    ));
                }
                Ok(Message::Hello(h)) if h.fingerprint != fingerprint => {
                    problem.get_or_insert(worker_error(
                        from,
                        format!(
                            "loaded a different configuration (fingerprint {:016x}, master {fingerprint:016x}); \
                             every rank must see the same --config file and flags",
                            h.fingerprint
                        ),
                    ));
                }
                Ok(Message::Hello(h)) => w.threads[slot] = (h.threads as usize).max(1),
                Ok(other) => {
                    problem.get_or_insert(worker_error(
                        from,
                        format!("sent {other:?} instead of hello"),
                    ));
                }
                Err(e) => {
                    problem.get_or_insert(worker_error(from, e));
                }
            }
        }
        match problem {
            None => Ok(w),
            Some(e) => {
                w.stop()?;
                Err(e)
            }
        }
    }

    /// Number of remote workers.
    pub fn count(&self) -> usize {
        self.threads.len()
    }

    /// Threads of each remote worker (worker `k` at index `k − 1`).
    pub fn threads(&self) -> &[usize] {
        &self.threads
    }

    /// Relative speeds of worker 0 (with `local_threads`) and the remote workers, used to
    /// split the next batch: threads times the measured rate per thread (the mean measured
    /// rate for a worker not measured yet, or 1 before any measurement).
    pub fn weights(&self, local_threads: usize) -> Vec<f64> {
        let measured: Vec<f64> = self.rates.iter().flatten().copied().collect();
        let default = if measured.is_empty() {
            1.0
        } else {
            measured.iter().sum::<f64>() / measured.len() as f64
        };
        std::iter::once(local_threads)
            .chain(self.threads.iter().copied())
            .zip(&self.rates)
            .map(|(t, r)| t.max(1) as f64 * r.unwrap_or(default))
            .collect()
    }

    /// Records that worker `k` (with `threads` threads) evaluated `tasks` tasks in
    /// `seconds`.
    fn measured(&mut self, k: usize, threads: usize, tasks: usize, seconds: f64) {
        if tasks == 0 || !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        let rate = tasks as f64 / seconds / threads.max(1) as f64;
        let slot = &mut self.rates[k];
        *slot = Some(match *slot {
            None => rate,
            Some(old) => old + RATE_SMOOTHING * (rate - old),
        });
    }

    /// Tells every worker to leave its loop (once; later calls do nothing).
    pub fn stop(&mut self) -> Result<(), EvalError> {
        if self.stopped {
            return Ok(());
        }
        self.stopped = true;
        let stop = Message::Stop.encode();
        let all: Vec<(usize, Vec<u64>)> = (1..=self.count()).map(|k| (k, stop.clone())).collect();
        self.transport.send(&all).map_err(|e| worker_error(0, e))
    }

    /// An evaluator for fitness function `fitness` that evaluates worker 0's share with
    /// `local` (which must compute the same function) and the rest on the workers.
    pub fn evaluator<L: Evaluator>(
        &mut self,
        local: L,
        fitness: FitnessId,
    ) -> DistributedEvaluator<'_, T, L> {
        DistributedEvaluator {
            workers: self,
            local,
            fitness,
        }
    }
}

/// Evaluates each batch on the master (worker 0, through its local evaluator) and on the
/// remote workers at once, and reassembles the fitnesses in task order.
///
/// After an error the workers' state is unknown; stop them and give up.
pub struct DistributedEvaluator<'a, T, L> {
    workers: &'a mut Workers<T>,
    local: L,
    fitness: FitnessId,
}

impl<T: Transport, L: Evaluator> Evaluator for DistributedEvaluator<'_, T, L> {
    fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, EvalError> {
        let local_threads = self.local.parallelism();
        let ranges = split(tasks.len(), &self.workers.weights(local_threads));
        let messages: Vec<(usize, Vec<u64>)> = ranges
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, r)| !r.is_empty())
            .map(|(k, r)| (k, encode_batch(self.fitness, &tasks[r.clone()])))
            .collect();
        self.workers
            .transport
            .send(&messages)
            .map_err(|e| worker_error(0, e))?;
        drop(messages);
        let mut out = vec![0.0; tasks.len()];
        // The local share runs while the workers compute theirs; its error (none for local
        // threads) is reported after the workers' answers are collected.
        let started = Instant::now();
        let local = self.local.evaluate(&tasks[ranges[0].clone()]);
        let local_seconds = started.elapsed().as_secs_f64();
        let mut pending: Vec<bool> = ranges.iter().map(|r| !r.is_empty()).collect();
        pending[0] = false;
        for _ in 0..pending.iter().filter(|&&p| p).count() {
            let (k, words) = self
                .workers
                .transport
                .receive()
                .map_err(|e| worker_error(0, e))?;
            if !pending.get(k).copied().unwrap_or(false) {
                return Err(worker_error(k, "answered a batch it was not sent"));
            }
            pending[k] = false;
            let r = ranges[k].clone();
            match Message::decode(&words).map_err(|e| worker_error(k, e))? {
                Message::Fitness { values, seconds } if values.len() == r.len() => {
                    out[r.clone()].copy_from_slice(&values);
                    let threads = self.workers.threads[k - 1];
                    self.workers.measured(k, threads, r.len(), seconds);
                }
                Message::Fitness { values, .. } => {
                    return Err(worker_error(
                        k,
                        format!("returned {} fitnesses for {} tasks", values.len(), r.len()),
                    ))
                }
                other => {
                    return Err(worker_error(
                        k,
                        format!("sent {other:?} instead of fitnesses"),
                    ))
                }
            }
        }
        let local = local?;
        if local.len() != ranges[0].len() {
            return Err(worker_error(0, "local evaluator returned a wrong count"));
        }
        out[ranges[0].clone()].copy_from_slice(&local);
        self.workers
            .measured(0, local_threads, ranges[0].len(), local_seconds);
        Ok(out)
    }

    fn parallelism(&self) -> usize {
        self.local.parallelism() + self.workers.threads.iter().sum::<usize>()
    }
}

/// Why a worker left its loop with an error.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The transport failed.
    #[error("transport: {0}")]
    Transport(#[from] TransportError),
    /// The master sent something undecodable.
    #[error("bad message from the master: {0}")]
    Protocol(#[from] ProtocolError),
    /// The master sent a message a worker does not expect.
    #[error("unexpected message from the master: {0}")]
    Unexpected(String),
    /// No fitness function for a batch's id.
    #[error("cannot evaluate for {id:?}: {message}")]
    Fitness {
        /// The id.
        id: FitnessId,
        /// Why.
        message: String,
    },
}

/// What a worker did before it was stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Served {
    /// Batches evaluated.
    pub batches: usize,
    /// Tasks evaluated.
    pub tasks: usize,
}

/// The worker loop: says hello (with `fingerprint` and `pool`'s thread count), then
/// evaluates each batch on `pool` with the fitness function `fitness_for` gives for its
/// id (rebuilt only when the id changes) and answers with the fitnesses, until the master
/// says stop.
pub fn serve<T, F>(
    transport: &mut T,
    fingerprint: u64,
    pool: &rayon::ThreadPool,
    mut fitness_for: impl FnMut(FitnessId) -> Result<F, String>,
) -> Result<Served, ServeError>
where
    T: WorkerTransport,
    F: FitnessFn,
{
    let hello = Hello {
        protocol: PROTOCOL,
        threads: pool.current_num_threads() as u64,
        fingerprint,
    };
    transport.send(&Message::Hello(hello).encode())?;
    let mut current: Option<(FitnessId, F)> = None;
    let mut served = Served::default();
    loop {
        let batch = match Message::decode(&transport.receive()?)? {
            Message::Batch(b) => b,
            Message::Stop => return Ok(served),
            other => return Err(ServeError::Unexpected(format!("{other:?}"))),
        };
        let f = match current.take() {
            Some((id, f)) if id == batch.fitness => f,
            _ => fitness_for(batch.fitness).map_err(|message| ServeError::Fitness {
                id: batch.fitness,
                message,
            })?,
        };
        let started = Instant::now();
        let values = evaluate_on(pool, &f, &batch.tasks());
        let seconds = started.elapsed().as_secs_f64();
        current = Some((batch.fitness, f));
        transport.send(&Message::Fitness { values, seconds }.encode())?;
        served.batches += 1;
        served.tasks += batch.keys.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::LocalEvaluator;
    use std::cell::Cell;
    use std::sync::mpsc::{channel, Receiver, Sender};

    /// A fitness whose every bit depends on the genes, the key and the function's id.
    #[derive(Clone)]
    struct Mix(FitnessId);
    impl FitnessFn for Mix {
        fn fitness(&self, g: &Genome, k: EvalKey) -> f64 {
            let s: f64 = g.0.iter().map(|x| (x * 1.7).sin()).sum();
            s / 3.0
                + (k.run * 1000 + k.generation * 100 + k.individual) as f64 * 1e-3
                + k.trial as f64 * 0.1
                + self.0.function as f64 * 7.0
                + (self.0.seed % 97) as f64
        }
    }

    fn mix_for(id: FitnessId) -> Result<Mix, String> {
        if id.function > 2 {
            return Err(format!("no function {}", id.function));
        }
        Ok(Mix(id))
    }

    /// Master side of an in-process transport (channels to worker threads).
    struct Channels {
        to: Vec<Sender<Vec<u64>>>,
        from: Receiver<(usize, Vec<u64>)>,
        sent: usize,
    }

    impl Transport for Channels {
        fn workers(&self) -> usize {
            self.to.len()
        }
        fn send(&mut self, messages: &[(usize, Vec<u64>)]) -> Result<(), TransportError> {
            for (k, m) in messages {
                self.to[k - 1]
                    .send(m.clone())
                    .map_err(|e| TransportError(e.to_string()))?;
                self.sent += 1;
            }
            Ok(())
        }
        fn receive(&mut self) -> Result<(usize, Vec<u64>), TransportError> {
            self.from.recv().map_err(|e| TransportError(e.to_string()))
        }
    }

    /// A worker's side of the in-process transport.
    struct WorkerEnd {
        k: usize,
        from: Receiver<Vec<u64>>,
        to: Sender<(usize, Vec<u64>)>,
    }

    impl WorkerTransport for WorkerEnd {
        fn receive(&mut self) -> Result<Vec<u64>, TransportError> {
            self.from.recv().map_err(|e| TransportError(e.to_string()))
        }
        fn send(&mut self, message: &[u64]) -> Result<(), TransportError> {
            self.to
                .send((self.k, message.to_vec()))
                .map_err(|e| TransportError(e.to_string()))
        }
    }

    fn channels(n: usize) -> (Channels, Vec<WorkerEnd>) {
        let (to_master, from) = channel();
        let mut to = Vec::new();
        let mut ends = Vec::new();
        for k in 1..=n {
            let (tx, rx) = channel();
            to.push(tx);
            ends.push(WorkerEnd {
                k,
                from: rx,
                to: to_master.clone(),
            });
        }
        (Channels { to, from, sent: 0 }, ends)
    }

    fn genomes(n: usize) -> Vec<Genome> {
        (0..n)
            .map(|i| {
                let mut g: Vec<f64> = (0..5).map(|j| (i * 5 + j) as f64 * 0.37 - 3.0).collect();
                // Values whose bits must survive the trip.
                g[0] = if i % 3 == 0 { -0.0 } else { g[0] };
                g[1] = if i % 4 == 1 {
                    f64::MIN_POSITIVE / 3.0
                } else {
                    g[1]
                };
                Genome(g)
            })
            .collect()
    }

    fn tasks(gs: &[Genome], generation: u64) -> Vec<Task<'_>> {
        gs.iter()
            .enumerate()
            .map(|(i, genome)| Task {
                genome,
                key: EvalKey {
                    run: 1 + i as u64 % 3,
                    generation,
                    individual: i as u64,
                    trial: 0,
                },
            })
            .collect()
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn distributed_fitnesses_equal_local_ones_bit_for_bit_in_task_order() {
        let ids = [
            FitnessId {
                function: 0,
                seed: 1,
            },
            FitnessId {
                function: 2,
                seed: 99,
            },
        ];
        for workers in [0, 1, 2, 3, 7] {
            let (transport, ends) = channels(workers);
            let served = std::thread::scope(|s| {
                let handles: Vec<_> = ends
                    .into_iter()
                    .enumerate()
                    .map(|(i, mut end)| {
                        s.spawn(move || {
                            // Uneven thread counts: 1, 2, 1, 2, ...
                            let pool = rayon::ThreadPoolBuilder::new()
                                .num_threads(1 + i % 2)
                                .build()
                                .unwrap();
                            serve(&mut end, 42, &pool, mix_for).unwrap()
                        })
                    })
                    .collect();
                let mut w = Workers::connect(transport, 42).unwrap();
                let want_threads: Vec<usize> = (0..workers).map(|i| 1 + i % 2).collect();
                assert_eq!(w.threads(), &want_threads[..]);
                let local_tasks = Cell::new(0);
                for (g, n) in SIZES.into_iter().enumerate() {
                    let gs = genomes(n);
                    let ts = tasks(&gs, g as u64);
                    for &id in &ids {
                        let mut local = LocalEvaluator::new(Mix(id), 2).unwrap();
                        let want = local.evaluate(&ts).unwrap();
                        let sent = w.transport.sent;
                        let got = {
                            let local = Counting {
                                inner: LocalEvaluator::new(Mix(id), 1).unwrap(),
                                tasks: &local_tasks,
                            };
                            let mut d = w.evaluator(local, id);
                            assert_eq!(d.parallelism(), 1 + want_threads.iter().sum::<usize>());
                            d.evaluate(&ts).unwrap()
                        };
                        assert_eq!(bits(&got), bits(&want), "{workers} workers, {n} tasks");
                        // At most one message per worker, none for an empty share.
                        assert!(w.transport.sent - sent <= n.min(workers), "{n} tasks");
                    }
                }
                let sent = w.transport.sent;
                w.stop().unwrap();
                w.stop().unwrap(); // idempotent: no second stop message
                assert_eq!(w.transport.sent, sent + workers);
                let served: Vec<Served> = handles.into_iter().map(|h| h.join().unwrap()).collect();
                (served, local_tasks.get())
            });
            // Every task was evaluated exactly once, here or on a worker.
            let (served, local_tasks) = served;
            let remote: usize = served.iter().map(|s| s.tasks).sum();
            assert_eq!(remote + local_tasks, 2 * SIZES.iter().sum::<usize>());
            assert!(served.iter().all(|s| s.batches <= 2 * SIZES.len()));
        }
    }

    /// Batch sizes of the equality test, from empty to more tasks than threads.
    const SIZES: [usize; 6] = [0, 1, 2, 5, 37, 100];

    /// A local evaluator that counts the tasks it was given.
    struct Counting<'c, L> {
        inner: L,
        tasks: &'c Cell<usize>,
    }

    impl<L: Evaluator> Evaluator for Counting<'_, L> {
        fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, EvalError> {
            self.tasks.set(self.tasks.get() + tasks.len());
            self.inner.evaluate(tasks)
        }
        fn parallelism(&self) -> usize {
            self.inner.parallelism()
        }
    }

    #[test]
    fn a_slow_worker_gets_a_smaller_share_of_the_next_batch() {
        let (transport, mut ends) = channels(1);
        let mut slow = ends.pop().unwrap();
        let id = FitnessId {
            function: 1,
            seed: 4,
        };
        let _master = std::thread::scope(|s| {
            let worker = s.spawn(move || {
                // Evaluates correctly but reports one task per second.
                let hello = Hello {
                    protocol: PROTOCOL,
                    threads: 1,
                    fingerprint: 0,
                };
                slow.send(&Message::Hello(hello).encode()).unwrap();
                let mut sizes = Vec::new();
                while let Message::Batch(b) = Message::decode(&slow.receive().unwrap()).unwrap() {
                    let values: Vec<f64> = b
                        .tasks()
                        .iter()
                        .map(|t| Mix(id).fitness(t.genome, t.key))
                        .collect();
                    sizes.push(values.len());
                    let seconds = values.len() as f64;
                    slow.send(&Message::Fitness { values, seconds }.encode())
                        .unwrap();
                }
                sizes
            });
            let mut w = Workers::connect(transport, 0).unwrap();
            assert_eq!(w.weights(1), vec![1.0, 1.0]);
            let gs = genomes(100);
            for g in 0..3 {
                let ts = tasks(&gs, g);
                let want = LocalEvaluator::new(Mix(id), 1)
                    .unwrap()
                    .evaluate(&ts)
                    .unwrap();
                let got = w
                    .evaluator(LocalEvaluator::new(Mix(id), 1).unwrap(), id)
                    .evaluate(&ts)
                    .unwrap();
                assert_eq!(bits(&got), bits(&want));
            }
            let weights = w.weights(1);
            assert!(weights[1] < weights[0] / 100.0, "{weights:?}");
            w.stop().unwrap();
            // First an even split, then almost nothing (the local threads are far faster).
            let sizes = worker.join().unwrap();
            assert_eq!(sizes[0], 50);
            assert!(sizes[1..].iter().all(|&n| n <= 1), "{sizes:?}");
            w
        });
    }

    #[test]
    fn split_covers_all_tasks_in_order_proportionally() {
        for n in [0, 1, 2, 3, 10, 99, 100, 3000] {
            for weights in [
                vec![1.0],
                vec![1.0, 1.0],
                vec![2.0, 1.0, 1.0],
                vec![1.0; 12],
                vec![0.0, 0.0],
                vec![4.0, 0.0, 4.0],
                vec![0.3, 1e-9, 2.7],
                vec![1.0, f64::NAN, -1.0, f64::INFINITY, 1.0],
            ] {
                let r = split(n, &weights);
                assert_eq!(r.len(), weights.len());
                assert_eq!(r[0].start, 0);
                assert_eq!(r.last().unwrap().end, n);
                for pair in r.windows(2) {
                    assert_eq!(pair[0].end, pair[1].start);
                }
                let usable = |w: f64| if w.is_finite() && w > 0.0 { w } else { 0.0 };
                let total: f64 = weights.iter().map(|&w| usable(w)).sum();
                for (range, &w) in r.iter().zip(&weights) {
                    let exact = if total == 0.0 {
                        n as f64 / weights.len() as f64
                    } else {
                        n as f64 * usable(w) / total
                    };
                    assert!(
                        (range.len() as f64 - exact).abs() <= 1.0,
                        "{n} {weights:?} {r:?}"
                    );
                }
            }
        }
        assert_eq!(split(5, &[1.0, 1.0, 1.0]), vec![0..2, 2..3, 3..5]);
        assert_eq!(split(100, &[1.0, 3.0]), vec![0..25, 25..100]);
        assert_eq!(split(9, &[1.0, f64::NAN, 2.0]), vec![0..3, 3..3, 3..9]);
    }

    #[test]
    fn messages_round_trip_and_malformed_ones_are_refused() {
        let gs = genomes(3);
        let ts = tasks(&gs, 4);
        let id = FitnessId {
            function: 1,
            seed: u64::MAX,
        };
        let words = encode_batch(id, &ts);
        // 4 header words, then 5 words + 5 genes per task: 1 + 4 + 3 × 10.
        assert_eq!(words.len(), 4 + 3 * (5 + 5));
        let Ok(Message::Batch(b)) = Message::decode(&words) else {
            panic!("not a batch");
        };
        assert_eq!(b.fitness, id);
        assert_eq!(b.keys, ts.iter().map(|t| t.key).collect::<Vec<_>>());
        for (a, t) in b.genomes.iter().zip(&ts) {
            assert_eq!(bits(&a.0), bits(&t.genome.0));
        }
        assert_eq!(Message::Batch(b.clone()).encode(), words);
        for m in [
            Message::Hello(Hello {
                protocol: PROTOCOL,
                threads: 8,
                fingerprint: 5,
            }),
            Message::Fitness {
                values: vec![1.5, -0.0, f64::NAN],
                seconds: 0.25,
            },
            Message::Fitness {
                values: vec![],
                seconds: 0.0,
            },
            Message::Stop,
        ] {
            let back = Message::decode(&m.encode()).unwrap();
            assert_eq!(format!("{back:?}"), format!("{m:?}"));
        }
        assert_eq!(Message::decode(&[]), Err(ProtocolError::UnknownKind(0)));
        assert_eq!(Message::decode(&[7]), Err(ProtocolError::UnknownKind(7)));
        assert_eq!(
            Message::decode(&words[..words.len() - 1]),
            Err(ProtocolError::Truncated("batch"))
        );
        let mut long = words.clone();
        long.push(0);
        assert_eq!(
            Message::decode(&long),
            Err(ProtocolError::Trailing("batch", 1))
        );
        // A corrupt count is refused before anything is allocated for it.
        assert_eq!(
            Message::decode(&[FITNESS, u64::MAX, 0, 1]),
            Err(ProtocolError::Truncated("fitness"))
        );
        assert_eq!(
            Message::decode(&[BATCH, 0, 0, 1 << 40]),
            Err(ProtocolError::Truncated("batch"))
        );
    }

    #[test]
    fn a_worker_with_another_configuration_is_refused_by_rank() {
        let (transport, ends) = channels(3);
        std::thread::scope(|s| {
            for (i, mut end) in ends.into_iter().enumerate() {
                s.spawn(move || {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(1)
                        .build()
                        .unwrap();
                    let fp = if i == 1 { 43 } else { 42 };
                    // Stopped right after hello: serves nothing.
                    assert_eq!(
                        serve(&mut end, fp, &pool, mix_for).unwrap(),
                        Served::default()
                    );
                });
            }
            let err = Workers::connect(transport, 42).err().unwrap();
            let msg = err.to_string();
            assert!(msg.starts_with("evaluation worker 2 failed"), "{msg}");
            assert!(msg.contains("different configuration"), "{msg}");
        });
    }

    #[test]
    fn a_worker_answering_with_the_wrong_count_is_named() {
        let (transport, mut ends) = channels(2);
        let mut bad = ends.pop().unwrap();
        // The master's end is returned from the scope so it outlives the worker threads.
        let _master = std::thread::scope(|s| {
            let mut good = ends.pop().unwrap();
            s.spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap();
                serve(&mut good, 1, &pool, mix_for).unwrap();
            });
            s.spawn(move || {
                let hello = Hello {
                    protocol: PROTOCOL,
                    threads: 1,
                    fingerprint: 1,
                };
                bad.send(&Message::Hello(hello).encode()).unwrap();
                let _batch = bad.receive().unwrap();
                let wrong = Message::Fitness {
                    values: vec![1.0],
                    seconds: 0.1,
                };
                bad.send(&wrong.encode()).unwrap();
                assert_eq!(bad.receive().unwrap(), Message::Stop.encode());
            });
            let mut w = Workers::connect(transport, 1).unwrap();
            let gs = genomes(9);
            let ts = tasks(&gs, 0);
            let id = FitnessId {
                function: 0,
                seed: 3,
            };
            let err = w
                .evaluator(LocalEvaluator::new(Mix(id), 1).unwrap(), id)
                .evaluate(&ts)
                .err()
                .unwrap();
            assert_eq!(
                err.to_string(),
                "evaluation worker 2 failed: returned 1 fitnesses for 3 tasks"
            );
            w.stop().unwrap();
            w
        });
    }

    #[test]
    fn a_worker_without_the_fitness_function_reports_it() {
        let (mut transport, mut ends) = channels(1);
        let mut end = ends.pop().unwrap();
        let gs = genomes(2);
        let ts = tasks(&gs, 0);
        let id = FitnessId {
            function: 9,
            seed: 0,
        };
        transport.send(&[(1, encode_batch(id, &ts))]).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let err = serve(&mut end, 0, &pool, mix_for).err().unwrap();
        assert_eq!(
            err.to_string(),
            "cannot evaluate for FitnessId { function: 9, seed: 0 }: no function 9"
        );
    }

    #[test]
    fn idle_pause_grows_with_waiting() {
        let p = |ms| idle_pause(Duration::from_millis(ms));
        assert_eq!(p(0), Duration::from_micros(50));
        assert_eq!(p(500), Duration::from_millis(1));
        assert_eq!(p(60_000), Duration::from_millis(10));
    }
}
