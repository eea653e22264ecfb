// Hit-rate report of face-api's expression net for one target class over frames (the largest face near the centre of each frame).
//
// Usage: node tools/eval/expressions.mjs --target CLASS [--skip N] [--baseline DIR] [--json] [--centred R]
//                                        [--detector ssd|tiny] [--min-score S] [--backend wasm|cpu] DIR_OR_IMAGES...
//   --target    neutral|happy|sad|angry|fearful|disgusted|surprised
//   --skip N    leave out the first N frames (after sorting) of the output and of the baseline
//   --baseline  the input frames: same metrics on them, and the rise of the target probability
//               (output minus input) over frames matched by file name that have a face in both
//   --json      one JSON object instead of the text report
//   --centred R only a face whose box centre is within R frame heights of the frame's centre is
//               the user's; a frame without one has lost the face. Without it a face the classifier
//               no longer finds at the centre is replaced by whichever bystander it finds.
// Hit = the target is the argmax class. Hit rate and means are over the frames with a face.
// Exit 1 if an image could not be read (it is counted under "errors") or no frame had a face.
import path from 'node:path';
import { init, analyze, detectorOptions, listImages, parseArgs, topExpression, EXPRESSIONS } from './lib.mjs';

const USAGE = 'usage: node tools/eval/expressions.mjs --target CLASS [--skip N] [--baseline DIR] [--json] [--centred R] '
  + '[--detector ssd|tiny] [--min-score S] [--backend wasm|cpu] DIR_OR_IMAGES...';

/** Target probability (or null when no face) per file name, and the report over the frames. */
async function measure(files, options, target, centred) {
  const perFrame = new Map();
  const sums = Object.fromEntries(EXPRESSIONS.map((k) => [k, 0]));
  const top = Object.fromEntries(EXPRESSIONS.map((k) => [k, 0]));
  const errors = [];
  let withFace = 0;
  for (const file of files) {
    let res;
    try {
      res = await analyze(file, options);
    } catch (e) {
      errors.push(`${file}: ${e.message ?? e}`);
      continue;
    }
    // The face the box works on: the largest near the centre (a face of the same size in a corner
    // counts a quarter), as the firmware's tracker chooses.
    const cx = res.width / 2, cy = res.height / 2, half = Math.hypot(cx, cy);
    const weight = (f) => {
      const r = Math.min(1, Math.hypot(f.box[0] + f.box[2] / 2 - cx, f.box[1] + f.box[3] / 2 - cy) / half);
      return f.box[2] * f.box[3] * (1 - 0.75 * r);
    };
    const near = (f) => centred === undefined
      || Math.hypot(f.box[0] + f.box[2] / 2 - cx, f.box[1] + f.box[3] / 2 - cy) <= centred * res.height;
    const face = res.faces.filter(near).reduce((a, f) => (a === null || weight(f) > weight(a) ? f : a), null);
    perFrame.set(path.basename(file), face ? face.expressions[target] : null);
    if (!face) continue;
    withFace++;
    for (const k of EXPRESSIONS) sums[k] += face.expressions[k];
    top[topExpression(face.expressions)]++;
  }
  const mean = Object.fromEntries(EXPRESSIONS.map((k) => [k, withFace ? sums[k] / withFace : null]));
  const report = {
    frames: files.length,
    frames_with_face: withFace,
    hit_rate: withFace ? top[target] / withFace : null,
    mean_target: mean[target],
    mean,
    top_histogram: top,
    errors,
  };
  return { report, perFrame };
}

const fmt = (v) => (v === null ? 'n/a' : v.toFixed(3));

function printText(title, target, rep) {
  console.log(`${title}: ${rep.frames} frames, ${rep.frames_with_face} with a face${rep.errors.length ? `, ${rep.errors.length} unreadable` : ''}`);
  console.log(`  hit rate (${target} is top): ${fmt(rep.hit_rate)}   mean p(${target}): ${fmt(rep.mean_target)}`);
  console.log(`  mean p:    ${EXPRESSIONS.map((k) => `${k} ${fmt(rep.mean[k])}`).join('  ')}`);
  console.log(`  top class: ${EXPRESSIONS.map((k) => `${k} ${rep.top_histogram[k]}`).join('  ')}`);
  for (const e of rep.errors) console.log(`  error: ${e}`);
}

async function main() {
  let flags, rest;
  try {
    ({ flags, rest } = parseArgs(process.argv.slice(2), {
      target: 'value', skip: 'value', baseline: 'value', json: 'bool', centred: 'value',
      detector: 'value', 'min-score': 'value', backend: 'value', help: 'bool',
    }));
  } catch (e) {
    console.error(`${e.message}\n${USAGE}`);
    return 2;
  }
  if (flags.help) { console.error(USAGE); return 0; }
  const target = flags.target;
  const skip = Number(flags.skip ?? 0);
  const minScore = flags['min-score'] === undefined ? undefined : Number(flags['min-score']);
  const centred = flags.centred === undefined ? undefined : Number(flags.centred);
  if (!EXPRESSIONS.includes(target) || !Number.isInteger(skip) || skip < 0 || rest.length === 0
      || (minScore !== undefined && !(minScore >= 0 && minScore <= 1))
      || (centred !== undefined && !(centred > 0))) {
    console.error(`${USAGE}\n  CLASS: ${EXPRESSIONS.join('|')}; N: integer >= 0; S: in [0, 1]; R: > 0`);
    return 2;
  }
  let options;
  try {
    options = detectorOptions(flags.detector ?? 'ssd', minScore);
    await init({ backend: flags.backend ?? 'wasm' });
  } catch (e) {
    console.error(`eval: ${e.message ?? e}`);
    return 2;
  }

  const out = await measure(listImages(rest).slice(skip), options, target, centred);
  const result = { target, skip, output: out.report };
  if (flags.baseline) {
    const base = await measure(listImages([flags.baseline]).slice(skip), options, target, centred);
    const rises = [];
    for (const [name, p] of out.perFrame) {
      const q = base.perFrame.get(name);
      if (p !== null && q !== null && q !== undefined) rises.push(p - q);
    }
    result.baseline = base.report;
    result.rise = { matched_frames: rises.length, mean: rises.length ? rises.reduce((a, b) => a + b, 0) / rises.length : null };
  }

  if (flags.json) {
    console.log(JSON.stringify(result));
  } else {
    printText('output', target, result.output);
    if (result.baseline) {
      printText('baseline', target, result.baseline);
      console.log(`rise of p(${target}), output - baseline: ${fmt(result.rise.mean)} over ${result.rise.matched_frames} matched frames`);
    }
  }
  const reports = [result.output, result.baseline].filter(Boolean);
  return reports.some((r) => r.errors.length || r.frames_with_face === 0) ? 1 : 0;
}

process.exitCode = await main();
