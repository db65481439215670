// Checks that validate.mjs accepts our manifests and rejects each kind of mistake it exists for.
// Run: node --test   (from deploy/validate, after npm ci)
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { test } from "node:test";
import { parse } from "yaml";
import { validateDocument, validateFiles } from "./validate.mjs";

const k8s = new URL("../k8s/", import.meta.url);
const load = (name) => parse(readFileSync(new URL(name, k8s), "utf8"));
const serverContainer = (deployment) => deployment.spec.template.spec.containers[0];

test("the shipped manifests are valid", async () => {
  const { documents, problems } = await validateFiles([k8s.pathname, new URL("sweep/", k8s).pathname]);
  assert.deepEqual(problems, []);
  assert.equal(documents, 5);
});

test("a misspelt field is reported as unknown", async () => {
  const d = load("deployment.yaml");
  const c = serverContainer(d);
  c.readinesProbe = c.readinessProbe;
  delete c.readinessProbe;
  const problems = await validateDocument(d, "d");
  assert.ok(problems.some((p) => p.includes("unknown field spec.template.spec.containers[0].readinesProbe")), problems.join("\n"));
});

test("free-form maps such as labels and resource limits are not unknown fields", async () => {
  const d = load("deployment.yaml");
  d.metadata.labels["example.com/any-key"] = "x";
  serverContainer(d).resources.limits["ephemeral-storage"] = "1Gi";
  assert.deepEqual(await validateDocument(d, "d"), []);
});

test("a value of the wrong type fails the Kubernetes schema", async () => {
  const d = load("deployment.yaml");
  serverContainer(d).readinessProbe.grpc.port = "grpc";
  const problems = await validateDocument(d, "d");
  assert.ok(problems.some((p) => p.includes("readinessProbe/grpc/port must be integer")), problems.join("\n"));
});

test("a missing required field fails the Kubernetes schema", async () => {
  const d = load("deployment.yaml");
  delete d.spec.selector;
  assert.notDeepEqual(await validateDocument(d, "d"), []);
});

test("a termination grace period not above preStop plus the server's shutdown grace is rejected", async () => {
  const d = load("deployment.yaml");
  d.spec.template.spec.terminationGracePeriodSeconds = 25;
  const problems = await validateDocument(d, "d");
  assert.ok(problems.some((p) => p.includes("terminationGracePeriodSeconds 25 must exceed")), problems.join("\n"));
});

test("an HTTP probe where a gRPC probe is required is rejected", async () => {
  const d = load("deployment.yaml");
  serverContainer(d).livenessProbe = { tcpSocket: { port: 50051 } };
  const problems = await validateDocument(d, "d");
  assert.ok(problems.some((p) => p.includes("livenessProbe must be a native gRPC probe")), problems.join("\n"));
});

test("a writable root filesystem is rejected", async () => {
  const d = load("deployment.yaml");
  serverContainer(d).securityContext.readOnlyRootFilesystem = false;
  const problems = await validateDocument(d, "d");
  assert.ok(problems.some((p) => p.includes("readOnlyRootFilesystem must be true")), problems.join("\n"));
});

test("a Service with a cluster IP is rejected (client-side balancing needs headless)", async () => {
  const s = load("service.yaml");
  delete s.spec.clusterIP;
  const problems = await validateDocument(s, "s");
  assert.ok(problems.some((p) => p.includes("must be headless")), problems.join("\n"));
});

test("a sweep Job whose slice count differs from its completions is rejected", async () => {
  const j = load("sweep/job.yaml");
  j.spec.completions = 5;
  const problems = await validateDocument(j, "j");
  assert.ok(problems.some((p) => p.includes("APSIS_SWEEP_SLICES 8 must equal spec.completions 5")), problems.join("\n"));
});

test("an unknown kind is rejected", async () => {
  const problems = await validateDocument({ apiVersion: "apps/v1", kind: "Deploymnet", metadata: {} }, "x");
  assert.deepEqual(problems, ["x: unknown kind Deploymnet in apps/v1"]);
});
