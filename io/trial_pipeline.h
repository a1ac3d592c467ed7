#pragma once
// A streamed trial read, checked, processed and committed on several threads (issue 19
// "Speed"): the ordered pipeline of `shct kinematics`, which keeps the cost of the
// per-frame work off the time a user sees.
//
// Three stages per chunk:
//   read     one chunk at a time, in file order (a reader is sequential), into a free
//            slot;
//   process  process(&worker, chunk, frames, &result): on any thread, chunks in
//            parallel, each thread with its own Worker (scratch) made by make_worker();
//   commit   commit(result, frames, estimated_frames) -> Status: one at a time, in
//            chunk order (estimated_frames: the source's EstimatedFrames after the
//            chunk was read, for progress displays).
// How a chunk is read depends on the source:
//   - with threads > 1 and a source that offers blocks (TrialSource::blocks(), CSV):
//     parsing is spread over the threads too (io/trial_block.h). `read` only cuts the
//     file into blocks of whole lines (Read: a large read, no row looked at); the
//     block is decoded into its chunk (Decode) on the thread that processes it, just
//     before process; the checks across rows (Check: t's grid, the rails, the gaps)
//     run in chunk order just before commit, and a block's error stops the pipeline
//     there — so the error returned is the first of the file, whichever block was
//     decoded first. A chunk is then a block's rows (~kTrialBlockBytes of text).
//   - else TrialSource::Next(chunk_frames) reads and checks the chunk in `read`.
// Chunk boundaries depend only on the file and on `chunk_frames` or the block size,
// never on the threads or their timing, and a chunk's result only on its own frames:
// whatever the thread count, commit sees the same frames in the same order — a caller
// whose results do not depend on where a chunk ends and whose commit only appends gets
// the same bytes on 1 thread as on 8. threads = 1 runs the stages in turn on the
// caller's thread (Next, process, commit, one slot: the one-thread path).
//
// A free thread reads if the reader is idle and a slot is free (reading bounds a
// pipeline whose processing is cheaper than parsing), else commits the next chunk if it
// is processed, else processes (decodes, then processes) the oldest chunk read, else
// waits. The caller's thread is one of the `threads`.
//
// Memory: `threads` + 2 slots (one for threads = 1), each a chunk (and its block) and
// its result; a slot is reused once its chunk is committed, so memory does not grow
// with the trial.
//
// Errors: the first reader error (in file order), or the first commit error, stops the
// pipeline: the work in flight finishes, nothing after it is committed, and the error
// is returned (a reader's error names file:line:col; the caller then writes nothing).
//
// Example usage:
//   struct Scratch { ... };  struct Rows { std::string text; };
//   Status st = RunTrialPipeline<Scratch, Rows>(
//       source.get(), 8192, /*threads=*/2, [] { return Scratch(); },
//       [&](Scratch* s, const Trial& chunk, size_t frames, Rows* out) { ... },
//       [&](const Rows& rows, size_t frames, size_t estimated) { ...; return
//       Status::Ok(); });

#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_block.h"
#include "io/trial_source.h"

namespace shct {

template <typename Worker,
          typename Result,
          typename MakeWorker,
          typename Process,
          typename Commit>
Status RunTrialPipeline(TrialSource* source,
                        size_t chunk_frames,
                        int threads,
                        MakeWorker make_worker,
                        Process process,
                        Commit commit) {
  const int n = threads < 1 ? 1 : threads;
  const size_t slots = n == 1 ? 1 : static_cast<size_t>(n) + 2;
  TrialBlockReader* const blocks = n > 1 ? source->blocks() : nullptr;
  enum class State { kFree, kRead, kProcessing, kProcessed };
  struct Slot {
    TrialBlock block;  // with blocks
    Trial chunk;
    size_t frames = 0, estimated = 0;
    Result result;
    State state = State::kFree;
  };
  std::vector<Slot> ring(slots);
  std::mutex mu;
  std::condition_variable changed;
  // Chunks by sequence number: [committed, processing) processed or being processed,
  // [processing, read) read and waiting; chunk s lives in ring[s % slots].
  size_t read = 0, processing = 0, committed = 0;
  bool reading = false, committing = false, at_end = false;
  Status error;

  const auto run = [&](Worker* worker) {
    std::unique_lock<std::mutex> lock(mu);
    for (;;) {
      if (!error.ok()) return;
      if (!reading && !at_end && read - committed < slots) {
        reading = true;
        Slot& s = ring[read % slots];
        lock.unlock();
        StatusOr<size_t> got = size_t{0};
        size_t estimated = 0;
        if (blocks != nullptr) {
          const StatusOr<bool> more = blocks->Read(&s.block);
          if (!more.ok()) {
            got = more.status();
          } else {
            got = *more ? size_t{1} : size_t{0};  // frames known once decoded
          }
        } else {
          got = source->Next(chunk_frames, &s.chunk);
          estimated = source->EstimatedFrames();
        }
        lock.lock();
        reading = false;
        if (!got.ok()) {
          error = got.status();
        } else if (*got == 0) {
          at_end = true;
        } else {
          s.frames = *got;
          s.estimated = estimated;
          s.state = State::kRead;
          ++read;
        }
        changed.notify_all();
        continue;
      }
      if (!committing && committed < read &&
          ring[committed % slots].state == State::kProcessed) {
        committing = true;
        Slot& s = ring[committed % slots];
        lock.unlock();
        Status st;
        if (blocks != nullptr) {
          st = blocks->Check(s.block, static_cast<const Trial&>(s.chunk));
          s.estimated = source->EstimatedFrames();
        }
        if (st.ok())
          st = commit(static_cast<const Result&>(s.result), s.frames, s.estimated);
        lock.lock();
        committing = false;
        if (!st.ok() && error.ok()) error = std::move(st);
        s.state = State::kFree;
        ++committed;
        changed.notify_all();
        continue;
      }
      if (processing < read) {
        Slot& s = ring[processing % slots];
        ++processing;
        s.state = State::kProcessing;
        lock.unlock();
        if (blocks != nullptr) s.frames = blocks->Decode(&s.block, &s.chunk);
        process(worker, static_cast<const Trial&>(s.chunk), s.frames, &s.result);
        lock.lock();
        s.state = State::kProcessed;
        changed.notify_all();
        continue;
      }
      if (at_end && committed == read) return;
      changed.wait(lock);
    }
  };

  std::vector<Worker> workers;
  workers.reserve(n);
  for (int i = 0; i < n; ++i) workers.push_back(make_worker());
  std::vector<std::thread> helpers;
  for (int i = 1; i < n; ++i) helpers.emplace_back(run, &workers[i]);
  run(&workers[0]);
  {
    // Wake the helpers still waiting (the end, or an error seen by this thread).
    std::lock_guard<std::mutex> lock(mu);
    changed.notify_all();
  }
  for (std::thread& t : helpers) t.join();
  if (error.ok() && blocks != nullptr) error = blocks->Finish();
  return error;
}

}  // namespace shct
