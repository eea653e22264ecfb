// Runs upstream face-api (tfjs WASM) on image files and prints one JSON line per image: faces, landmarks, expressions.
//
// Usage: node tools/eval/faceapi.mjs [--detector ssd|tiny] [--min-score S] [--backend wasm|cpu] IMAGE_OR_DIR...
//   --detector   ssd = SsdMobilenetv1Options (default), tiny = TinyFaceDetectorOptions with inputSize 416
//   --min-score  minConfidence (ssd) or scoreThreshold (tiny); default 0.5, face-api's own default
//   --backend    tfjs backend (default wasm; falls back to cpu with a warning on stderr)
// A directory stands for its .png/.jpg files, sorted by name. An unreadable image prints {"image", "error"}
// and the run goes on; the exit code is then 1. "ms" is the pipeline time for that image (decode excluded).
import { faceapi, tf, init, analyze, detectorOptions, listImages, parseArgs } from './lib.mjs';

const USAGE = 'usage: node tools/eval/faceapi.mjs [--detector ssd|tiny] [--min-score S] [--backend wasm|cpu] IMAGE_OR_DIR...';

async function main() {
  let flags, rest;
  try {
    ({ flags, rest } = parseArgs(process.argv.slice(2), { detector: 'value', 'min-score': 'value', backend: 'value', help: 'bool' }));
  } catch (e) {
    console.error(`${e.message}\n${USAGE}`);
    return 2;
  }
  if (flags.help || rest.length === 0) {
    console.error(USAGE);
    return flags.help ? 0 : 2;
  }
  const minScore = flags['min-score'] === undefined ? undefined : Number(flags['min-score']);
  if (minScore !== undefined && !(minScore >= 0 && minScore <= 1)) {
    console.error(`--min-score must be in [0, 1], got "${flags['min-score']}"`);
    return 2;
  }
  let options;
  try {
    options = detectorOptions(flags.detector ?? 'ssd', minScore);
  } catch (e) {
    console.error(e.message);
    return 2;
  }
  try {
    const backend = await init({ backend: flags.backend ?? 'wasm' });
    console.error(`eval: face-api ${faceapi.version}, tfjs ${tf.version_core}, backend ${backend}`);
  } catch (e) {
    console.error(`eval: ${e.message ?? e}`);
    return 2;
  }

  let failed = false;
  for (const image of listImages(rest)) {
    try {
      console.log(JSON.stringify(await analyze(image, options)));
    } catch (e) {
      failed = true;
      console.log(JSON.stringify({ image, error: `${image}: ${e.message ?? e}` }));
    }
  }
  return failed ? 1 : 0;
}

process.exitCode = await main();
