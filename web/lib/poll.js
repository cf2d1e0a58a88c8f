// Polling that stops with its page: `step` runs, then again `everyMs` later, until it returns false or the
// page's signal aborts. A hidden tab waits until it is shown again instead of polling for nobody.

export async function poll(step, everyMs, signal, onError) {
  while (!signal.aborted) {
    let more = true;
    try {
      more = await step();
    } catch (error) {
      if (signal.aborted) return;
      onError?.(error);
    }
    if (more === false || signal.aborted) return;
    await sleep(everyMs, signal);
    while (document.hidden && !signal.aborted) await sleep(500, signal);
  }
}

function sleep(ms, signal) {
  return new Promise((resolve) => {
    const t = setTimeout(resolve, ms);
    signal.addEventListener("abort", () => (clearTimeout(t), resolve()), { once: true });
  });
}
