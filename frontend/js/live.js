// Follow a running optimisation: Server-Sent Events on /optimisations/{id}/events, polling when SSE is not
// available (no EventSource, a proxy that buffers streams, repeated connection errors, an API key).

import { ApiError, TERMINAL, apiKey, eventsUrl, getOptimisation, getProgress } from "./api.js";

const POLL_INTERVAL = 1500; // ms
const SSE_ERRORS_BEFORE_POLLING = 3;

/** `partial` (a status event, a progress row, an API answer) merged into `job`, except that a finished job
 * stays finished: the answer to a cancel, read while the study still ran, can arrive after its `end` event
 * (the worker holding the database), and must not bring "running" back to a page whose stream has closed. */
export function mergeJob(job, partial) {
  if (TERMINAL.has(job.status) && partial?.status && !TERMINAL.has(partial.status)) {
    const { status: _stale, ...rest } = partial;
    return { ...job, ...rest };
  }
  return { ...job, ...partial };
}

/**
 * Calls onProgress(row) once per new generation (ProgressPublic), onStatus(job) when the job's state
 * changes, and onEnd(job) once when it is finished (job.status "deleted" if it went away).
 * after: the last generation the caller already has. transport: "auto" (SSE, falling back to polling)
 * or "poll". Returns {close(), get transport()}.
 */
export function followJob(id, { onProgress = () => {}, onStatus = () => {}, onEnd = () => {} }, { after = -1, transport = "auto" } = {}) {
  let closed = false;
  let last = after;
  let source = null;
  let timer = null;
  let mode = null;

  const progress = (row) => {
    if (row.generation <= last) return;
    last = row.generation;
    onProgress(row);
  };
  const end = (job) => {
    if (closed) return;
    close();
    onEnd(job);
  };

  function startSse() {
    mode = "sse";
    let errors = 0;
    source = new EventSource(`${eventsUrl(id)}?after=${last}`);
    source.addEventListener("progress", (e) => { errors = 0; progress(JSON.parse(e.data)); });
    source.addEventListener("status", (e) => { errors = 0; onStatus(JSON.parse(e.data)); });
    source.addEventListener("end", (e) => end(JSON.parse(e.data))); // close before the browser reconnects
    source.onerror = () => {
      if (closed) return;
      errors += 1;
      if (source.readyState === EventSource.CLOSED || errors >= SSE_ERRORS_BEFORE_POLLING) {
        source.close();
        source = null;
        startPolling();
      }
    };
  }

  function startPolling() {
    mode = "poll";
    let status = null;
    const tick = async () => {
      if (closed) return;
      try {
        const [job, history] = await Promise.all([getOptimisation(id), getProgress(id, last)]);
        if (closed) return;
        history.history.forEach(progress);
        if (job.status !== status) {
          status = job.status;
          onStatus(job);
        }
        if (TERMINAL.has(job.status)) return end(job);
      } catch (error) {
        if (error instanceof ApiError && error.status === 404) return end({ id, status: "deleted" });
        // network hiccup: try again at the next tick
      }
      timer = setTimeout(tick, POLL_INTERVAL);
    };
    tick();
  }

  function close() {
    closed = true;
    source?.close();
    clearTimeout(timer);
  }

  // EventSource cannot send an Authorization header: with an API key, poll.
  if (transport === "auto" && typeof EventSource !== "undefined" && !apiKey.get()) startSse();
  else startPolling();
  return { close, get transport() { return mode; } };
}

/** How far a job is, 0..1: a finished study is complete even when a tolerance stopped it early. */
export function doneFraction(job) {
  if (job.status === "succeeded") return 1;
  return job.n_gen ? Math.min(1, job.generation / job.n_gen) : 0;
}

/**
 * Run fn at most once per `ms` however often schedule() is called (the last state wins): progress rows
 * arrive in bursts, and redrawing a figure for each would saturate the page.
 */
export function throttled(fn, ms) {
  let timer = null;
  return {
    schedule() {
      timer ??= setTimeout(() => {
        timer = null;
        fn();
      }, ms);
    },
    cancel() {
      clearTimeout(timer);
      timer = null;
    },
  };
}
