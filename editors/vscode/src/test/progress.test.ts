import * as assert from "node:assert/strict";
import { test } from "node:test";

import { MotionProgress, progressTitle } from "../progress";

test("a run's progress (matched by the server's title) goes to its notification as increments", () => {
  const progress = new MotionProgress();
  const plan: { message?: string; increment?: number }[] = [];
  const forget = progress.expect(progressTitle("Plan", "Car"), (step) => plan.push(step));
  assert.equal(progress.handle("other", { kind: "begin", title: "Generating java code" }), false);
  assert.equal(progress.handle("dcml-1", { kind: "begin", title: "Plan Car", percentage: 0 }), true);
  assert.equal(progress.handle("dcml-1", { kind: "report", message: "1200 propagations", percentage: 30 }), true);
  progress.handle("dcml-1", { kind: "report", message: "2400 propagations", percentage: 45 });
  progress.handle("dcml-1", { kind: "report", message: "queued", percentage: 45 });
  assert.deepEqual(plan, [
    { message: "1200 propagations (30 %)", increment: 30 },
    { message: "2400 propagations (45 %)", increment: 15 },
    { message: "queued (45 %)" },
  ]);
  assert.equal(progress.handle("dcml-1", { kind: "end" }), true);
  assert.equal(progress.handle("dcml-1", { kind: "report", percentage: 50 }), false, "forgotten after its end");
  forget();
  assert.equal(progress.handle("dcml-2", { kind: "begin", title: "Plan Car" }), false, "no run waits any more");
});

test("two runs of one title: the oldest takes the first begin", () => {
  const progress = new MotionProgress();
  const seen: string[] = [];
  progress.expect("Simulate A", () => seen.push("first"));
  progress.expect("Simulate A", () => seen.push("second"));
  progress.handle(7, { kind: "begin", title: "Simulate A" });
  progress.handle(8, { kind: "begin", title: "Simulate A" });
  progress.handle(8, { kind: "report", percentage: 10 });
  progress.handle(7, { kind: "report", percentage: 10 });
  assert.deepEqual(seen, ["second", "first"]);
});
