// The server's work-done progress of a motion run, forwarded into the extension's own notification (which has a
// Cancel button) instead of languageclient's status-bar spinner (which has none). No `vscode` import: unit-tested
// with plain Node.

/** What the server sends on a progress token (LSP's WorkDoneProgressBegin / Report / End). */
export interface ProgressValue {
  kind: "begin" | "report" | "end";
  title?: string;
  message?: string;
  percentage?: number;
}

/** Where a run's progress goes: `vscode.Progress.report` takes an increment, not a percentage. */
export type ProgressSink = (step: { message?: string; increment?: number }) => void;

interface Waiting {
  title: string;
  sink: ProgressSink;
  reported: number;
}

/**
 * The motion runs waiting for their progress. The server creates the token itself and names the run in its begin
 * ("Plan DifferentialDrive": the command's title and the model), so a begin is matched to the oldest run of that title
 * not matched yet; its reports and end then follow the token.
 */
export class MotionProgress {
  private readonly waiting: Waiting[] = [];
  private readonly byToken = new Map<string | number, Waiting>();

  /** A run of `title` starts: its progress goes to `sink` until the returned function is called. */
  expect(title: string, sink: ProgressSink): () => void {
    const run: Waiting = { title, sink, reported: 0 };
    this.waiting.push(run);
    return () => {
      const at = this.waiting.indexOf(run);
      if (at >= 0) {
        this.waiting.splice(at, 1);
      }
      for (const [token, other] of this.byToken) {
        if (other === run) {
          this.byToken.delete(token);
        }
      }
    };
  }

  /** Whether the progress on `token` is a motion run's (then it was forwarded to its sink). */
  handle(token: string | number, value: ProgressValue): boolean {
    let run = this.byToken.get(token);
    if (!run && value.kind === "begin") {
      const at = this.waiting.findIndex((w) => w.title === value.title);
      if (at >= 0) {
        run = this.waiting.splice(at, 1)[0];
        this.byToken.set(token, run);
      }
    }
    if (!run) {
      return false;
    }
    if (value.kind === "end") {
      this.byToken.delete(token);
      return true;
    }
    const step: { message?: string; increment?: number } = {};
    if (value.message) {
      step.message = value.percentage !== undefined ? `${value.message} (${Math.round(value.percentage)} %)` : value.message;
    }
    if (typeof value.percentage === "number" && value.percentage > run.reported) {
      step.increment = value.percentage - run.reported;
      run.reported = value.percentage;
    }
    if (step.message !== undefined || step.increment !== undefined) {
      run.sink(step);
    }
    return true;
  }
}

/** The title the server gives a run's progress (motion.py: `f"{COMMANDS[command]} {model}"`). */
export function progressTitle(commandTitle: string, model: string): string {
  return `${commandTitle} ${model}`;
}
