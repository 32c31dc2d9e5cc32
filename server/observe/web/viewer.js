// footfall live viewer: a level's mesh coloured by layer and, live, one stream's characters
// (animated and corrected feet, reference rays and hits, ground normals, locked feet, pelvis
// offsets, contact weights). Data: GET /api/levels, /api/level?id=, /api/streams and the
// server-sent events of /api/events?stream=N. World frame: right-handed, +Y up, meters.
'use strict';

const params = new URLSearchParams(location.search);
const state = {
  streamId: params.has('stream') ? Number(params.get('stream')) : null,
  levelId: params.get('level'),      // null: the level of the watched stream
  levelShown: null,
  follow: params.get('follow') || '',
  followJump: params.has('follow'),
  paused: false,
  stepOnce: false,
  events: null,
  lastFrame: null,
  history: [],                       // contact weights of the followed character, per frame
};
// What tests read (tests/observe/viewer_browser_test.cc).
window.footfallViewer = {ready: false, framesShown: 0, frameId: null, stream: null,
                         levelId: null, levelTriangles: 0, feet: [], errors: []};
window.addEventListener('error', (e) => window.footfallViewer.errors.push(String(e.message)));

// ---- scene ----
const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.domElement.id = 'view';
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1d21);
const camera = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.05, 5000);
camera.position.set(6, 5, 9);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 0.8));
const grid = new THREE.GridHelper(200, 200, 0x3a3f44, 0x30343a);  // 1 m cells at y = 0
grid.position.y = -0.002;
scene.add(grid);
const sun = new THREE.DirectionalLight(0xffffff, 0.6);
sun.position.set(5, 10, 3);
scene.add(sun);
let controls = null;
if (THREE.OrbitControls) {
  controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 0, 0);
  controls.update();
}
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});

// 32 layer colours: a fixed hue walk, so a layer keeps its colour across levels.
const layerMaterials = [];
for (let layer = 0; layer < 32; ++layer) {
  const color = layer === 0 ? new THREE.Color(0x6f7b74)
                            : new THREE.Color().setHSL((0.08 + layer * 0.381966) % 1, 0.45, 0.58);
  layerMaterials.push(new THREE.MeshLambertMaterial({color, side: THREE.DoubleSide}));
}
let levelMesh = null;

async function showLevel(id) {
  if (!id || id === state.levelShown) return;
  state.levelShown = id;
  const response = await fetch('api/level?id=' + encodeURIComponent(id));
  if (!response.ok) throw new Error('level ' + id + ': HTTP ' + response.status);
  const buffer = await response.arrayBuffer();
  const header = new DataView(buffer);
  const magic = String.fromCharCode(...new Uint8Array(buffer, 0, 4));
  if (magic !== 'FFLV') throw new Error('level ' + id + ': not a level blob');
  const vertices = header.getUint32(4, true);
  const triangles = header.getUint32(8, true);
  let offset = 12;
  const positions = new Float32Array(buffer.slice(offset, offset + vertices * 12));
  offset += vertices * 12;
  const indices = new Uint32Array(buffer.slice(offset, offset + triangles * 12));
  offset += triangles * 12;
  const layers = new Uint8Array(buffer, offset, triangles);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setIndex(new THREE.BufferAttribute(indices, 1));
  // Triangles come grouped by layer: one draw group per run.
  for (let start = 0; start < triangles;) {
    let end = start;
    while (end < triangles && layers[end] === layers[start]) ++end;
    geometry.addGroup(start * 3, (end - start) * 3, layers[start]);
    start = end;
  }
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  if (levelMesh) {
    scene.remove(levelMesh);
    levelMesh.geometry.dispose();
  }
  levelMesh = new THREE.Mesh(geometry, layerMaterials);
  levelMesh.name = 'level';
  scene.add(levelMesh);
  const box = geometry.boundingBox;
  const center = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  if (!state.follow && controls) {
    controls.target.copy(center);
    camera.position.copy(center).add(new THREE.Vector3(0.35, 0.45, 0.6).multiplyScalar(size));
    controls.update();
  }
  camera.far = Math.max(100, size * 4);
  camera.updateProjectionMatrix();
  window.footfallViewer.levelId = id;
  window.footfallViewer.levelTriangles = geometry.index.count / 3;
  document.getElementById('level').value = id;
}

// ---- live markers (pooled) ----
const footGeometry = new THREE.BoxGeometry(0.1, 0.04, 0.24);
const animatedMaterial = new THREE.MeshBasicMaterial({color: 0x9a9a9a, wireframe: true});
const correctedMaterial = new THREE.MeshLambertMaterial({color: 0x3ecf6a});
const lockedMaterial = new THREE.MeshLambertMaterial({color: 0xe8463c});
const floatingMaterial = new THREE.MeshLambertMaterial({color: 0x777777, transparent: true,
                                                        opacity: 0.5});
const hitGeometry = new THREE.SphereGeometry(0.025, 8, 6);
const hitMaterial = new THREE.MeshBasicMaterial({color: 0xf2c94c});
const pools = {animated: [], corrected: [], hit: []};
const markers = new THREE.Group();
scene.add(markers);
function pooled(pool, index, geometry, material) {
  while (pool.length <= index) {
    const mesh = new THREE.Mesh(geometry, material);
    markers.add(mesh);
    pool.push(mesh);
  }
  const mesh = pool[index];
  mesh.visible = true;
  mesh.material = material;
  return mesh;
}
function makeLines(color) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6), 3));
  const lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({color}));
  lines.frustumCulled = false;
  scene.add(lines);
  return lines;
}
const rayLines = makeLines(0xf2c94c);
const normalLines = makeLines(0x4fa3ff);
const pelvisLines = makeLines(0xc86bfa);
function setLines(lines, values) {
  let attribute = lines.geometry.getAttribute('position');
  if (attribute.array.length < values.length) {
    attribute = new THREE.BufferAttribute(new Float32Array(values.length * 2), 3);
    lines.geometry.setAttribute('position', attribute);
  }
  attribute.array.set(values);
  attribute.needsUpdate = true;
  lines.geometry.setDrawRange(0, values.length / 3);
}

function applyFrame(frame) {
  const feet = frame.feet;
  const shown = [];
  const rays = [];
  const normals = [];
  const pelvis = [];
  for (let i = 0; i < feet.length; ++i) {
    const f = feet[i];
    const animated = pooled(pools.animated, i, footGeometry, animatedMaterial);
    animated.position.set(f[0], f[1], f[2]);
    animated.quaternion.set(f[20], f[21], f[22], f[23]);
    const grounded = f[18] === 1;
    const locked = f[19] === 1;
    const corrected = pooled(pools.corrected, i, footGeometry,
                             locked ? lockedMaterial : grounded ? correctedMaterial
                                                                : floatingMaterial);
    corrected.position.set(f[3], f[4], f[5]);
    corrected.quaternion.set(f[24], f[25], f[26], f[27]);
    corrected.scale.setScalar(0.6 + 0.4 * f[16]);
    shown.push([corrected.position.x, corrected.position.y, corrected.position.z]);
    rays.push(f[12], f[13], f[14], f[12], f[13] - f[15], f[14]);
    const hit = pooled(pools.hit, i, hitGeometry, hitMaterial);
    hit.visible = grounded;
    hit.position.set(f[6], f[7], f[8]);
    if (grounded) normals.push(f[6], f[7], f[8], f[6] + 0.25 * f[9], f[7] + 0.25 * f[10],
                               f[8] + 0.25 * f[11]);
  }
  for (const pool of Object.values(pools)) {
    for (let i = feet.length; i < pool.length; ++i) pool[i].visible = false;
  }
  for (const c of frame.characters) {
    // From 1 m above the root (a stand-in for the hips) by the pelvis offset.
    pelvis.push(c[1], c[2] + 1.0, c[3], c[1] + c[4], c[2] + 1.0 + c[5], c[3] + c[6]);
  }
  setLines(rayLines, rays);
  setLines(normalLines, normals);
  setLines(pelvisLines, pelvis);
  followCamera(frame);
  recordHistory(frame);
  updateFollowList(frame);
  const v = window.footfallViewer;
  v.framesShown += 1;
  v.frameId = frame.frame_id;
  v.stream = frame.stream;
  v.feet = shown;
  v.ready = levelMesh !== null && state.levelShown === frame.level;
  document.getElementById('status').textContent =
      `stream ${frame.stream} · frame ${frame.frame_id} · t ${frame.time_s.toFixed(2)} s · ` +
      `${frame.characters.length} characters · server ${(frame.server_time_us / 1000).toFixed(2)} ms` +
      (state.paused ? ' · paused' : '');
}

function followed(frame) {
  if (!state.follow) return null;
  return frame.characters.find((c) => c[0] === state.follow) || null;
}
// Follows a character: the camera keeps its offset to the character (jumping close to it first).
function setFollow(id) {
  state.follow = id;
  state.followJump = id !== '';
  state.history = [];
  document.getElementById('follow').value = id;
}
function followCamera(frame) {
  const c = followed(frame);
  if (!c || !controls) return;
  const target = new THREE.Vector3(c[1], c[2] + 0.5, c[3]);
  if (state.followJump) {
    state.followJump = false;
    camera.position.copy(target).add(new THREE.Vector3(-3.0, 2.4, 4.2));
  } else {
    camera.position.add(target.clone().sub(controls.target));
  }
  controls.target.copy(target);
  controls.update();
}
function recordHistory(frame) {
  const c = followed(frame) || frame.characters[0];
  if (!c) return;
  const weights = [];
  for (let k = 0; k < c[8]; ++k) weights.push(frame.feet[c[7] + k][17]);
  state.history.push(weights);
  if (state.history.length > 240) state.history.shift();
  drawTimeline(c[0]);
}
const footColors = ['#3ecf6a', '#4fa3ff', '#f2c94c', '#c86bfa'];
function drawTimeline(id) {
  const canvas = document.getElementById('timeline');
  const g = canvas.getContext('2d');
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.fillStyle = '#aaa';
  g.fillText('contact weight, character ' + id, 6, 12);
  const h = canvas.height - 20;
  for (let foot = 0; foot < 4; ++foot) {
    g.strokeStyle = footColors[foot];
    g.beginPath();
    let started = false;
    state.history.forEach((weights, i) => {
      if (foot >= weights.length) return;
      const x = (i / 240) * canvas.width;
      const y = 16 + (1 - weights[foot]) * h;
      if (started) g.lineTo(x, y); else g.moveTo(x, y);
      started = true;
    });
    g.stroke();
  }
}
let followIds = '';
function updateFollowList(frame) {
  const ids = frame.characters.slice(0, 200).map((c) => c[0]);
  const key = ids.join(',');
  if (key === followIds) return;
  followIds = key;
  const select = document.getElementById('follow');
  select.innerHTML = '<option value="">free camera</option>' +
      ids.map((id) => `<option value="${id}">character ${id}</option>`).join('');
  select.value = state.follow;
}

// ---- data ----
// The server sends numbers as integers in fixed units (viewer_server.cc ToJson): lengths, normals
// and rotations times scale[0], weights times scale[1]. Back to meters and unit values, in place.
function decodeFrame(frame) {
  const [length, weight] = frame.scale || [1, 1];
  for (const c of frame.characters) {
    for (let k = 1; k <= 6; ++k) c[k] /= length;
  }
  for (const f of frame.feet) {
    for (let k = 0; k <= 15; ++k) f[k] /= length;
    f[16] /= weight;
    f[17] /= weight;
    for (let k = 20; k <= 27; ++k) f[k] /= length;
  }
  return frame;
}
function watch(streamId) {
  if (state.events) state.events.close();
  state.streamId = streamId;
  state.history = [];
  state.events = new EventSource('api/events?stream=' + streamId);
  state.events.onmessage = (message) => {
    const frame = decodeFrame(JSON.parse(message.data));
    state.lastFrame = frame;
    if (state.paused && !state.stepOnce) return;
    state.stepOnce = false;
    const level = state.levelId || frame.level;
    if (level !== state.levelShown) {
      showLevel(level).then(() => applyFrame(frame)).catch(report);
    } else {
      applyFrame(frame);
    }
  };
  // The server went away or restarted: EventSource reconnects by itself (every few seconds).
  state.events.onerror = () => {
    document.getElementById('status').textContent = `stream ${streamId}: no connection, retrying`;
  };
  state.events.addEventListener('end', () => {
    document.getElementById('status').textContent = `stream ${streamId} ended`;
    state.events.close();
  });
}
function report(error) {
  window.footfallViewer.errors.push(String(error));
  document.getElementById('status').textContent = String(error);
}

async function refreshLists() {
  const [levels, streams] = await Promise.all([
    fetch('api/levels').then((r) => r.json()), fetch('api/streams').then((r) => r.json())]);
  const select = document.getElementById('level');
  const options = '<option value="">level of the stream</option>' +
      levels.map((l) => `<option value="${l.id}">${l.id} (${l.triangles} triangles)</option>`)
          .join('');
  if (select.dataset.options !== options) {
    select.innerHTML = options;
    select.dataset.options = options;
    select.value = state.levelId || '';
  }
  const body = document.querySelector('#streams tbody');
  body.innerHTML = streams.map((s) =>
      `<tr data-id="${s.id}" class="${s.id === state.streamId ? 'watched' : ''}"><td>${s.id}</td>` +
      `<td>${s.peer}</td><td>${s.level}</td><td>${s.characters}</td><td>${s.rate_hz}</td>` +
      `<td>${s.server_time_ms.toFixed(2)}</td><td>${s.answer_ms.toFixed(2)}</td></tr>`).join('');
  for (const row of body.querySelectorAll('tr')) {
    row.onclick = () => watch(Number(row.dataset.id));
  }
  if (state.streamId === null && streams.length > 0) watch(streams[0].id);
  if (state.streamId === null && levels.length > 0) {
    await showLevel(state.levelId || levels[0].id);
    window.footfallViewer.ready = true;  // nothing to stream: the level alone
  }
}

document.getElementById('level').onchange = (e) => {
  state.levelId = e.target.value || null;
  const level = state.levelId || (state.lastFrame && state.lastFrame.level);
  if (level) showLevel(level).catch(report);
};
document.getElementById('follow').onchange = (e) => setFollow(e.target.value);
document.getElementById('pause').onclick = () => {
  state.paused = !state.paused;
  document.getElementById('pause').textContent = state.paused ? 'play' : 'pause';
  document.getElementById('step').disabled = !state.paused;
};
document.getElementById('step').onclick = () => {
  state.stepOnce = true;
};

function render() {
  requestAnimationFrame(render);
  renderer.render(scene, camera);
}
render();
if (state.levelId) showLevel(state.levelId).catch(report);
if (state.streamId !== null) watch(state.streamId);
refreshLists().catch(report);
setInterval(() => refreshLists().catch(report), 1000);
