// Shared by the eval tools: tfjs WASM backend init, face-api models from node_modules, image decoding, one pipeline.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
// face-api's node-wasm build requires exactly "@tensorflow/tfjs" and "@tensorflow/tfjs-backend-wasm" and
// re-exports them, so faceapi.tf is the one tfjs instance everything uses.
const faceapi = require('@vladmandic/face-api/dist/face-api.node-wasm.js');
const wasm = require('@tensorflow/tfjs-backend-wasm');
const jpeg = require('jpeg-js');
const { PNG } = require('pngjs');

export const tf = faceapi.tf;
export { faceapi };
export const EXPRESSIONS = ['neutral', 'happy', 'sad', 'angry', 'fearful', 'disgusted', 'surprised'];
export const MODEL_DIR = path.join(path.dirname(require.resolve('@vladmandic/face-api/package.json')), 'model');
const WASM_DIR = path.join(path.dirname(require.resolve('@tensorflow/tfjs-backend-wasm/package.json')), 'dist');

let ready = null;

/** Sets up the backend ('wasm', falling back to 'cpu' with a warning) and loads the nets once; returns the backend name. */
export function init({ backend = 'wasm' } = {}) {
  ready ??= (async () => {
    if (backend === 'wasm') {
      wasm.setWasmPaths(WASM_DIR + path.sep); // local .wasm files, never a CDN
      try {
        if (!(await tf.setBackend('wasm'))) throw new Error('setBackend returned false');
      } catch (e) {
        process.stderr.write(`eval: wasm backend failed (${e.message ?? e}); falling back to cpu\n`);
        backend = 'cpu';
      }
    }
    if (backend !== 'wasm' && !(await tf.setBackend(backend))) throw new Error(`backend ${backend} unavailable`);
    await tf.ready();
    await Promise.all([
      faceapi.nets.ssdMobilenetv1.loadFromDisk(MODEL_DIR),
      faceapi.nets.tinyFaceDetector.loadFromDisk(MODEL_DIR),
      faceapi.nets.faceLandmark68Net.loadFromDisk(MODEL_DIR),
      faceapi.nets.faceExpressionNet.loadFromDisk(MODEL_DIR),
    ]);
    return tf.getBackend();
  })();
  return ready;
}

/** Decodes a .jpg/.jpeg/.png file (by content) to an int32 RGB tensor [H, W, 3]; throws on unreadable files. */
export function readImage(file) {
  const buf = fs.readFileSync(file);
  let width, height, data, channels;
  if (buf[0] === 0xff && buf[1] === 0xd8) {
    ({ width, height, data } = jpeg.decode(buf, { useTArray: true, formatAsRGBA: false }));
    channels = 3;
  } else if (buf.subarray(1, 4).toString('latin1') === 'PNG') {
    ({ width, height, data } = PNG.sync.read(buf)); // always 8-bit RGBA
    channels = 4;
  } else {
    throw new Error('not a JPEG or PNG file');
  }
  const rgb = new Int32Array(width * height * 3);
  for (let i = 0, j = 0; i < rgb.length; i += 3, j += channels) {
    rgb[i] = data[j];
    rgb[i + 1] = data[j + 1];
    rgb[i + 2] = data[j + 2];
  }
  return tf.tensor3d(rgb, [height, width, 3], 'int32');
}

/** Expands arguments: a directory becomes its .png/.jpg/.jpeg files, sorted by name; files are kept as given. */
export function listImages(args) {
  const out = [];
  for (const a of args) {
    if (fs.existsSync(a) && fs.statSync(a).isDirectory()) {
      out.push(...fs.readdirSync(a).filter((f) => /\.(png|jpe?g)$/i.test(f)).sort().map((f) => path.join(a, f)));
    } else {
      out.push(a);
    }
  }
  return out;
}

/** face-api's own pipeline: detectAllFaces(options).withFaceLandmarks().withFaceExpressions(). */
export function detectorOptions(detector = 'ssd', minScore) {
  if (detector === 'ssd') return new faceapi.SsdMobilenetv1Options({ minConfidence: minScore ?? 0.5 });
  if (detector === 'tiny') return new faceapi.TinyFaceDetectorOptions({ inputSize: 416, scoreThreshold: minScore ?? 0.5 });
  throw new Error(`unknown detector "${detector}" (ssd|tiny)`);
}

const r = (v) => Math.round(v * 100) / 100;
const p = (v) => Math.round(v * 1e6) / 1e6;

/** Runs the pipeline on one image file; returns {image, width, height, faces, ms} (box and landmarks in input pixels). */
export async function analyze(file, options) {
  const tensor = readImage(file);
  try {
    const [height, width] = tensor.shape;
    const t0 = performance.now();
    const results = await faceapi.detectAllFaces(tensor, options).withFaceLandmarks().withFaceExpressions();
    const ms = performance.now() - t0;
    const faces = results.map(({ detection, landmarks, expressions }) => ({
      box: [detection.box.x, detection.box.y, detection.box.width, detection.box.height].map(r),
      score: p(detection.score),
      landmarks: landmarks.positions.map((pt) => [r(pt.x), r(pt.y)]),
      expressions: Object.fromEntries(EXPRESSIONS.map((k) => [k, p(expressions[k])])),
    }));
    return { image: file, width, height, faces, ms: Math.round(ms) };
  } finally {
    tensor.dispose();
  }
}

/** Name of the most probable class of an expressions object. */
export function topExpression(expr) {
  return EXPRESSIONS.reduce((best, k) => (expr[k] > expr[best] ? k : best), EXPRESSIONS[0]);
}

/** Minimal flag parser: {flags, rest}; `spec` maps flag name -> 'value' | 'bool'. Throws on an unknown flag. */
export function parseArgs(argv, spec) {
  const flags = {};
  const rest = [];
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (!a.startsWith('--')) { rest.push(a); continue; }
    const [name, inline] = a.slice(2).split(/=(.*)/s, 2);
    if (!(name in spec)) throw new Error(`unknown option --${name}`);
    if (spec[name] === 'bool') flags[name] = true;
    else if (inline !== undefined) flags[name] = inline;
    else if (i + 1 < argv.length) flags[name] = argv[++i];
    else throw new Error(`--${name} needs a value`);
  }
  return { flags, rest };
}
