// The result panel of the motion commands: one webview, reopened in place on every run. A run shows at once as
// running (with Cancel), then its result (with a button that runs it again and one that opens the plot full size), or
// what stopped it.
import * as vscode from "vscode";

import { MOTION_COMMANDS, MotionArguments, MotionResult, endedHtml, nonce, panelHtml, runningHtml } from "./motion";

export const PANEL_TYPE = "dcml.motionResult";

type Rerun = (command: string, args: MotionArguments) => Thenable<unknown>;

export class MotionPanel {
  private static current: MotionPanel | undefined;
  private last: { command: string; args: MotionArguments } | undefined;
  private cancel: (() => void) | undefined;
  private plot: string | undefined;
  /** The run the panel shows (see `running`). */
  private run = 0;
  private static runs = 0;
  /** The width the panel's page last said its plot has, and who waits for it. */
  private width: number | undefined;
  private widthWaiters: ((width: number) => void)[] = [];

  private constructor(
    private readonly panel: vscode.WebviewPanel,
    private readonly rerun: Rerun,
  ) {
    panel.onDidDispose(() => {
      if (MotionPanel.current === this) {
        MotionPanel.current = undefined;
      }
    });
    panel.webview.onDidReceiveMessage((message: { type?: string; width?: unknown }) => {
      if (message?.type === "size" && typeof message.width === "number" && message.width > 0) {
        this.width = message.width;
        this.widthWaiters.splice(0).forEach((resolve) => resolve(message.width as number));
      } else if (message?.type === "again" && this.last) {
        void this.rerun(this.last.command, this.last.args);
      } else if (message?.type === "cancel") {
        this.cancel?.();
      } else if (message?.type === "open" && this.plot) {
        void openPlot(this.plot);
      }
    });
  }

  /** The open panel, else a new one beside the editor (not taking the focus). */
  private static view(rerun: Rerun): MotionPanel {
    if (!MotionPanel.current) {
      const panel = vscode.window.createWebviewPanel(
        PANEL_TYPE,
        "DCML",
        { viewColumn: vscode.ViewColumn.Beside, preserveFocus: true },
        { enableScripts: true, localResourceRoots: [] },
      );
      MotionPanel.current = new MotionPanel(panel, rerun);
    }
    return MotionPanel.current;
  }

  private render(command: string, args: MotionArguments, model: string, html: (csp: string, once: string) => string) {
    this.last = { command, args };
    this.panel.title = `DCML ${MOTION_COMMANDS[command] ?? ""}: ${model}`;
    this.panel.webview.html = html(this.panel.webview.cspSource, nonce());
    this.panel.reveal(undefined, true);
  }

  /** A run of `command` with `args` has started: the panel says so at once; its Cancel button runs `cancel`. Returns
   * the run's number, for `ended`. */
  static running(command: string, args: MotionArguments, cancel: () => void, rerun: Rerun): number {
    const view = MotionPanel.view(rerun);
    view.run = ++MotionPanel.runs;
    view.cancel = cancel;
    view.plot = undefined;
    view.render(command, args, args.model, (csp, once) => runningHtml(command, args.model, csp, once));
    return view.run;
  }

  /** The width of the panel's plot (CSS px): the one its page said last, else (a new panel) the one its first page
   * says, waited for at most `wait` ms; undefined without a panel or an answer. */
  static async plotWidth(wait: number): Promise<number | undefined> {
    const view = MotionPanel.current;
    if (!view) {
      return undefined;
    }
    if (view.width !== undefined) {
      return view.width;
    }
    return await new Promise<number | undefined>((resolve) => {
      const timer = setTimeout(() => resolve(view.width), wait);
      view.widthWaiters.push((width) => {
        clearTimeout(timer);
        resolve(width);
      });
    });
  }

  /** Show `result` of `command` run with `args`. */
  static show(result: MotionResult, command: string, args: MotionArguments, rerun: Rerun): void {
    const view = MotionPanel.view(rerun);
    view.cancel = undefined;
    view.plot = result.files.plot;
    view.render(command, args, result.model, (csp, once) => panelHtml(result, csp, once));
  }

  /** The run failed (`failed`) or was cancelled: the panel says so, instead of "running" for ever. Only into an open
   * panel, and only while it shows that run. */
  static ended(run: number, command: string, args: MotionArguments, text: string, failed: boolean): void {
    const view = MotionPanel.current;
    if (!view || view.run !== run) {
      return;
    }
    view.cancel = undefined;
    view.render(command, args, args.model, (csp, once) => endedHtml(command, args.model, text, failed, csp, once));
  }
}

/** The plot at its own size, in an editor of its own (VS Code's image preview; as text where it has none). */
async function openPlot(path: string): Promise<void> {
  const uri = path.includes("://") ? vscode.Uri.parse(path) : vscode.Uri.file(path);
  try {
    await vscode.commands.executeCommand("vscode.openWith", uri, "imagePreview.previewEditor");
  } catch {
    await vscode.commands.executeCommand("vscode.open", uri);
  }
}
