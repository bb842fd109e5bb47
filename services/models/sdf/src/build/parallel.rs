//! Splitting grid work across all cores, with a progress bar for long builds.

use indicatif::{ProgressBar, ProgressStyle};

/// Threads to use: every core the process may run on.
pub fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `work(index, piece)` on every `chunk`-long piece of `data` (the last may be
/// shorter), spread over all cores in contiguous runs of pieces.
pub fn for_each_chunk<T: Send>(
    data: &mut [T],
    chunk: usize,
    work: impl Fn(usize, &mut [T]) + Sync,
) {
    let chunk = chunk.max(1);
    let pieces = data.len().div_ceil(chunk);
    let pieces_per_thread = pieces.div_ceil(threads()).max(1);
    std::thread::scope(|scope| {
        for (t, run) in data.chunks_mut(pieces_per_thread * chunk).enumerate() {
            let work = &work;
            scope.spawn(move || {
                for (k, piece) in run.chunks_mut(chunk).enumerate() {
                    work(t * pieces_per_thread + k, piece);
                }
            });
        }
    });
}

/// A bar on stderr for `total` steps; hidden when stderr is not a terminal, or when the work
/// is too small to need one.
pub fn progress(total: u64, what: &str) -> ProgressBar {
    if total < 2_000_000 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {percent}%")
        .expect("a valid template");
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}
