#!/usr/bin/env node
// Offline validation of Apsis's Kubernetes manifests.
//
// Usage: node validate.mjs <file.yaml|dir>...   (a directory means its *.yaml / *.yml files)
//
// For every YAML document:
//  1. the schema: the kubernetes-models class for its apiVersion/kind, `new Kind(doc).validate()`
//     (Kubernetes' OpenAPI schemas; types, formats, required fields);
//  2. unknown fields: the same compiled schema run over a recording proxy of the document; any
//     key the schema never looked at is not a field of that type (the schemas here do not set
//     additionalProperties: false, so a misspelt `readinesProbe` would otherwise pass silently,
//     whereas the API server rejects it under strict field validation);
//  3. Apsis's deployment rules (see deploy/README.md): resources, gRPC probes, non-root,
//     read-only root, the shutdown budget, the headless Service, the Indexed Job's slicing.
// Exits 1 with one line per problem, 0 when everything is valid.
import { readFileSync, readdirSync, statSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { parseAllDocuments } from "yaml";

/** Module of kubernetes-models for an apiVersion: "apps/v1" -> kubernetes-models/apps/v1. */
function modelModule(apiVersion) {
  return `kubernetes-models/${apiVersion}`;
}

/** Name of the compiled schema: "autoscaling/v2" + HorizontalPodAutoscaler ->
 * IoK8sApiAutoscalingV2HorizontalPodAutoscaler; core "v1" -> IoK8sApiCoreV1<Kind>. */
function schemaName(apiVersion, kind) {
  const parts = apiVersion.split("/");
  const group = parts.length === 1 ? "core" : parts[0].replace(/\.k8s\.io$/, "");
  const version = parts[parts.length - 1];
  const cap = (s) => s.charAt(0).toUpperCase() + s.slice(1);
  const groupName = group.split(".").map(cap).join("");
  return `IoK8sApi${groupName}${cap(version)}${kind}`;
}

/** Wraps `value` so that every property read is recorded in `seen` (object -> Set of keys). */
function recording(value, seen) {
  if (value === null || typeof value !== "object") return value;
  const keys = new Set();
  seen.set(value, keys);
  const wrapped = Array.isArray(value)
    ? value.map((v) => recording(v, seen))
    : Object.fromEntries(Object.entries(value).map(([k, v]) => [k, recording(v, seen)]));
  return new Proxy(wrapped, {
    get(target, key, receiver) {
      if (typeof key === "string") keys.add(key);
      return Reflect.get(target, key, receiver);
    },
    ownKeys(target) {
      // Iterating an object (a map such as labels or resources.limits) reads all of its keys.
      for (const k of Reflect.ownKeys(target)) if (typeof k === "string") keys.add(k);
      return Reflect.ownKeys(target);
    },
    has(target, key) {
      if (typeof key === "string") keys.add(key);
      return Reflect.has(target, key);
    },
  });
}

/** Paths of keys in `doc` that the schema validator never read. */
function unknownFields(doc, seen, path = "") {
  if (doc === null || typeof doc !== "object") return [];
  const keys = seen.get(doc) ?? new Set();
  const out = [];
  if (Array.isArray(doc)) {
    doc.forEach((v, i) => out.push(...unknownFields(v, seen, `${path}[${i}]`)));
    return out;
  }
  for (const [k, v] of Object.entries(doc)) {
    const p = path ? `${path}.${k}` : k;
    if (!keys.has(k)) out.push(p);
    else out.push(...unknownFields(v, seen, p));
  }
  return out;
}

function describeAjvErrors(err) {
  const list = err?.errors ?? err?.details ?? [];
  if (Array.isArray(list) && list.length > 0) {
    return list.map((e) => `${e.instancePath || "/"} ${e.message}${e.params ? " " + JSON.stringify(e.params) : ""}`);
  }
  return [String(err?.message ?? err)];
}

// ---- Apsis deployment rules ------------------------------------------------------------------

function flagValue(args, flag) {
  const i = (args ?? []).indexOf(flag);
  if (i >= 0 && i + 1 < args.length) return args[i + 1];
  const eq = (args ?? []).find((a) => a.startsWith(`${flag}=`));
  return eq ? eq.slice(flag.length + 1) : undefined;
}

function podRules(kind, podSpec, where, { server }) {
  const problems = [];
  const podSc = podSpec.securityContext ?? {};
  for (const c of podSpec.containers ?? []) {
    const at = `${where} container ${c.name}`;
    const sc = c.securityContext ?? {};
    if (!(sc.runAsNonRoot ?? podSc.runAsNonRoot)) problems.push(`${at}: runAsNonRoot must be true`);
    if (sc.readOnlyRootFilesystem !== true) problems.push(`${at}: readOnlyRootFilesystem must be true`);
    if (sc.allowPrivilegeEscalation !== false) problems.push(`${at}: allowPrivilegeEscalation must be false`);
    for (const section of ["requests", "limits"]) {
      for (const res of ["cpu", "memory"]) {
        if (c.resources?.[section]?.[res] === undefined) problems.push(`${at}: resources.${section}.${res} is missing`);
      }
    }
    if (!server) continue;
    for (const probe of ["readinessProbe", "livenessProbe"]) {
      if (!c[probe]?.grpc) problems.push(`${at}: ${probe} must be a native gRPC probe`);
    }
    const graceS = Number(flagValue(c.args, "--shutdown-grace-s"));
    if (!Number.isFinite(graceS)) {
      problems.push(`${at}: args must set --shutdown-grace-s (the budget below depends on it)`);
      continue;
    }
    const preStop = c.lifecycle?.preStop?.exec?.command ?? [];
    const preStopS = preStop[0] === "sleep" ? Number(preStop[1]) : 0;
    const terminationS = podSpec.terminationGracePeriodSeconds ?? 30;
    if (!(terminationS > graceS + preStopS)) {
      problems.push(
        `${at}: terminationGracePeriodSeconds ${terminationS} must exceed preStop ${preStopS} s + --shutdown-grace-s ${graceS}`,
      );
    }
  }
  return problems;
}

function apsisRules(doc, where) {
  switch (doc.kind) {
    case "Deployment":
      return podRules(doc.kind, doc.spec.template.spec, where, { server: true });
    case "Service":
      return doc.spec?.clusterIP === "None" ? [] : [`${where}: the Service must be headless (clusterIP: None)`];
    case "Job": {
      const problems = podRules(doc.kind, doc.spec.template.spec, where, { server: false });
      if (doc.spec.completionMode !== "Indexed") problems.push(`${where}: completionMode must be Indexed`);
      for (const c of doc.spec.template.spec.containers ?? []) {
        const slices = (c.env ?? []).find((e) => e.name === "APSIS_SWEEP_SLICES")?.value;
        if (slices !== undefined && Number(slices) !== doc.spec.completions) {
          problems.push(`${where}: APSIS_SWEEP_SLICES ${slices} must equal spec.completions ${doc.spec.completions}`);
        }
      }
      return problems;
    }
    default:
      return [];
  }
}

/** Cross-document rules: the HPA and the PDB must point at the Deployment's pods. */
function crossRules(docs) {
  const problems = [];
  const deployments = docs.filter((d) => d.doc.kind === "Deployment");
  const matches = (selector, labels) =>
    Object.entries(selector?.matchLabels ?? {}).every(([k, v]) => labels?.[k] === v);
  for (const { doc, where } of docs) {
    if (doc.kind === "HorizontalPodAutoscaler") {
      const ref = doc.spec.scaleTargetRef;
      if (!deployments.some((d) => d.doc.metadata.name === ref.name && ref.kind === "Deployment")) {
        problems.push(`${where}: scaleTargetRef ${ref.kind}/${ref.name} is not among the manifests`);
      }
    }
    if (doc.kind === "PodDisruptionBudget" || doc.kind === "Service") {
      const selector = doc.kind === "Service" ? { matchLabels: doc.spec.selector } : doc.spec.selector;
      if (!deployments.some((d) => matches(selector, d.doc.spec.template.metadata?.labels))) {
        problems.push(`${where}: selector matches no Deployment's pods`);
      }
    }
  }
  return problems;
}

// ---- main ------------------------------------------------------------------------------------

export async function validateDocument(doc, where) {
  const problems = [];
  if (!doc || typeof doc !== "object" || !doc.apiVersion || !doc.kind) {
    return [`${where}: not a Kubernetes object (apiVersion and kind are required)`];
  }
  let mod;
  try {
    mod = await import(modelModule(doc.apiVersion));
  } catch {
    return [`${where}: unknown apiVersion ${doc.apiVersion}`];
  }
  const Model = mod[doc.kind];
  if (typeof Model !== "function") return [`${where}: unknown kind ${doc.kind} in ${doc.apiVersion}`];
  try {
    new Model(doc).validate();
  } catch (err) {
    for (const line of describeAjvErrors(err)) problems.push(`${where}: ${line}`);
    return problems;
  }
  // The package does not export its compiled schemas; load the one the model class uses.
  const schemaFile = `./node_modules/kubernetes-models/_schemas/${schemaName(doc.apiVersion, doc.kind)}.mjs`;
  const schema = await import(new URL(schemaFile, import.meta.url).href);
  const seen = new Map();
  schema.validate(recording(doc, seen));
  for (const p of unknownFields(doc, seen)) problems.push(`${where}: unknown field ${p}`);
  if (problems.length === 0) problems.push(...apsisRules(doc, where));
  return problems;
}

export async function validateFiles(paths) {
  const files = [];
  for (const p of paths) {
    if (statSync(p).isDirectory()) {
      for (const f of readdirSync(p).sort()) if (/\.ya?ml$/.test(f)) files.push(join(p, f));
    } else {
      files.push(p);
    }
  }
  const problems = [];
  const docs = [];
  for (const file of files) {
    const parsed = parseAllDocuments(readFileSync(file, "utf8"));
    const list = Array.isArray(parsed) ? parsed : [parsed];
    for (const [i, d] of list.entries()) {
      const where = `${file}#${i} ${d.toJS?.()?.kind ?? ""}`.trim();
      if (d.errors.length > 0) {
        for (const e of d.errors) problems.push(`${file}#${i}: YAML: ${e.message}`);
        continue;
      }
      const doc = d.toJS();
      if (doc === null) continue;
      const found = await validateDocument(doc, where);
      problems.push(...found);
      if (found.length === 0) docs.push({ doc, where });
    }
  }
  problems.push(...crossRules(docs));
  return { files, documents: docs.length, problems };
}

if (import.meta.url === pathToFileURL(process.argv[1] ?? "").href) {
  const paths = process.argv.slice(2);
  if (paths.length === 0) {
    console.error("usage: node validate.mjs <file.yaml|dir>...");
    process.exit(2);
  }
  const { files, documents, problems } = await validateFiles(paths);
  for (const p of problems) console.error(p);
  if (problems.length > 0) {
    console.error(`validate: ${problems.length} problem(s) in ${files.length} file(s)`);
    process.exit(1);
  }
  console.log(`validate: ${documents} Kubernetes object(s) in ${files.length} file(s) are valid`);
}
