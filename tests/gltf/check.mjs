// What glTF's own tools find in poser2hanim's outputs, as one JSON line per file, for tests/test_gltf_tools.py
// to judge: the Khronos glTF-Validator's counts and first messages, then three.js's GLTFLoader under node
// (its skinned meshes, bones, clips, the bones' world positions as loaded, the weights' worst sum, and
// how far the first clip moves the right wrist by its middle, as a share of the figure's height).
//   node check.mjs FILE.glb|FILE.gltf ...
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

// three.js's FileLoader (used for a .gltf's buffers) reports progress with the browser's ProgressEvent
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};
const HANDS = ['r_wrist', 'r_radiocarpal'];  // H-Anim 1.0's and 2.0's name of the right wrist

const readBeside = (file, uri) => new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri))));

async function validate(file, bytes) {
  const report = await validator.validateBytes(bytes, {
    uri: file, maxIssues: 100,
    externalResourceFunction: (uri) => new Promise((ok, no) => { try { ok(readBeside(file, uri)); } catch (e) { no(e.toString()); } }),
  });
  const n = report.issues;
  return { errors: n.numErrors, warnings: n.numWarnings, infos: n.numInfos, hints: n.numHints,
           messages: n.messages.filter(m => m.severity <= 1).slice(0, 5).map(m => `${m.code} ${m.pointer || ''} ${m.message}`) };
}

async function load(file, bytes) {
  // fetch under node reads data: URIs but not files: a buffer beside the .gltf goes in as a data: URI
  const manager = new THREE.LoadingManager();
  manager.setURLModifier(url => url.startsWith('data:') ? url
    : 'data:application/octet-stream;base64,' + Buffer.from(fs.readFileSync(url)).toString('base64'));
  const loader = new GLTFLoader(manager);
  const data = file.endsWith('.gltf') ? new TextDecoder().decode(bytes) : bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  return new Promise((ok, no) => loader.parse(data, path.dirname(path.resolve(file)) + '/', ok, no));
}

function worstWeightSum(skinned) {
  let worst = 0;
  for (const m of skinned) {
    const w = m.geometry.attributes.skinWeight;
    if (!w) return Infinity;
    for (let i = 0; i < w.count; i++) worst = Math.max(worst, Math.abs(w.getX(i) + w.getY(i) + w.getZ(i) + w.getW(i) - 1));
  }
  return worst;
}

function facts(gltf) {
  const scene = gltf.scene;
  const skinned = []; const bones = new Map();
  scene.traverse(o => { if (o.isSkinnedMesh) skinned.push(o); if (o.isBone) bones.set(o.name, o); });
  scene.updateMatrixWorld(true);
  const where = (o) => new THREE.Vector3().setFromMatrixPosition(o.matrixWorld).toArray();
  const out = {
    skinnedMeshes: skinned.length, bones: bones.size, boneNames: [...bones.keys()],
    joints: Object.fromEntries([...bones].map(([name, bone]) => [name, where(bone)])),
    clips: gltf.animations.map(c => ({ name: c.name, duration: c.duration, tracks: c.tracks.length })),
    worstWeightSumError: worstWeightSum(skinned),
    materials: [...new Set(skinned.map(m => m.material.name))],
  };
  const box = new THREE.Box3().setFromObject(scene);
  out.height = box.max.y - box.min.y;
  const hand = HANDS.map(n => bones.get(n)).find(Boolean);
  if (gltf.animations.length && hand) {
    const mixer = new THREE.AnimationMixer(scene); const clip = gltf.animations[0];
    mixer.clipAction(clip).play();
    const at = (t) => { mixer.setTime(t); scene.updateMatrixWorld(true); return new THREE.Vector3().setFromMatrixPosition(hand.matrixWorld); };
    out.handTravel = at(0).distanceTo(at(clip.duration / 2)) / out.height;
  }
  return out;
}

for (const file of process.argv.slice(2)) {
  const out = { file };
  try {
    const bytes = new Uint8Array(fs.readFileSync(file));
    out.validator = await validate(file, bytes);
    Object.assign(out, facts(await load(file, bytes)));
  } catch (e) { out.error = String(e && e.stack || e); }
  console.log(JSON.stringify(out));
}
