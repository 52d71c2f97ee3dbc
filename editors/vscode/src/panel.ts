// The result panel of the motion commands: one webview, reopened in place on every run, with a button that runs the
// last command again.
import * as vscode from "vscode";

import { MOTION_COMMANDS, MotionArguments, MotionResult, nonce, panelHtml } from "./motion";

export const PANEL_TYPE = "dcml.motionResult";

export class MotionPanel {
  private static current: MotionPanel | undefined;
  private last: { command: string; args: MotionArguments } | undefined;

  private constructor(
    private readonly panel: vscode.WebviewPanel,
    private readonly rerun: (command: string, args: MotionArguments) => Thenable<unknown>,
  ) {
    panel.onDidDispose(() => {
      if (MotionPanel.current === this) {
        MotionPanel.current = undefined;
      }
    });
    panel.webview.onDidReceiveMessage((message: { type?: string }) => {
      if (message?.type === "again" && this.last) {
        void this.rerun(this.last.command, this.last.args);
      }
    });
  }

  /** Show `result` of `command` run with `args`: in the open panel if there is one, else in a new one beside. */
  static show(
    result: MotionResult,
    command: string,
    args: MotionArguments,
    rerun: (command: string, args: MotionArguments) => Thenable<unknown>,
  ): void {
    let view = MotionPanel.current;
    if (!view) {
      const panel = vscode.window.createWebviewPanel(
        PANEL_TYPE,
        "DCML",
        { viewColumn: vscode.ViewColumn.Beside, preserveFocus: true },
        { enableScripts: true, localResourceRoots: [] },
      );
      view = MotionPanel.current = new MotionPanel(panel, rerun);
    }
    view.last = { command, args };
    view.panel.title = `DCML ${MOTION_COMMANDS[command] ?? ""}: ${result.model}`;
    view.panel.webview.html = panelHtml(result, view.panel.webview.cspSource, nonce());
    view.panel.reveal(undefined, true);
  }
}
