// The report's 3D view (docs/files.md "The 3D view").  The build computed, with catr_fab's forward
// kinematics, every matrix this script uses: per segment Q = T_z(q), Z(theta_M) per value of its
// theta_M slider, and per value of its D_p slider the segment's arc A and each tube's cell step C.
// This script only multiplies them: segment transform Q Z A Z^T, cell k of a tube at Q Z C^k; it
// evaluates no formula of the model.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const data = JSON.parse(document.getElementById("view-data").textContent);

function bytes(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}
function numbers(b64, size, get) {
  const b = bytes(b64);
  const view = new DataView(b.buffer);
  const n = b.length / size;
  const out = new Array(n);
  for (let i = 0; i < n; i++) out[i] = get.call(view, size * i, true);
  return out;
}
const f64 = (b64) => numbers(b64, 8, DataView.prototype.getFloat64);
const f32 = (b64) => Float32Array.from(numbers(b64, 4, DataView.prototype.getFloat32));
const u32 = (b64) => Uint32Array.from(numbers(b64, 4, DataView.prototype.getUint32));
const matrix = (values, k) => new THREE.Matrix4().fromArray(values, 16 * k);

const segments = data.segments.map((s) => ({
  name: s.name, q: s.q, Dp: f64(s.Dp), thetaM: f64(s.thetaM), Q: matrix(f64(s.Q), 0), Z: f64(s.Z), A: f64(s.A),
  stretch: f64(s.stretch), flags: bytes(s.flags), i: s.Dp_start, m: s.thetaM_start,
  tubes: s.tubes.map((t) => ({ ...t, cells: f64(t.cells) })),
}));

// --- scene -------------------------------------------------------------------------------------
const canvas = document.getElementById("view-canvas");
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 5000);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x666677, 1.6));
const light = new THREE.DirectionalLight(0xffffff, 1.8);
camera.add(light);
light.position.set(1, 1, 2);
scene.add(camera);
scene.add(new THREE.AxesHelper(5));

const COLOURS = [{ outer: 0x7f96b8, inner: 0xd08a3c }, { outer: 0x5d8c6a, inner: 0xb45a6e }];
const outerMaterials = [];

function material(j, which) {
  const c = COLOURS[j % COLOURS.length][which];
  const m = new THREE.MeshStandardMaterial({ color: c, metalness: 0.3, roughness: 0.5, flatShading: true,
                                             side: THREE.DoubleSide });
  if (which === "outer") outerMaterials.push(m);
  return m;
}

function cellGeometry(t) {
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(f32(t.positions), 3));
  g.setIndex(new THREE.BufferAttribute(u32(t.index), 1));
  return g;
}

// A plain tube of unit length along z (the uncut base and tip sections), scaled per use.
function sleeveGeometry(t) {
  const pts = [[t.R_i, 0], [t.R_o, 0], [t.R_o, 1], [t.R_i, 1], [t.R_i, 0]].map(([r, z]) => new THREE.Vector2(r, z));
  const g = new THREE.LatheGeometry(pts, 48);
  g.rotateX(Math.PI / 2);
  return g;
}

function placed(mesh) {
  mesh.matrixAutoUpdate = false;
  scene.add(mesh);
  return mesh;
}

for (const [j, s] of segments.entries()) {
  for (const t of s.tubes) {
    const mat = material(j, t.which);
    t.instances = placed(new THREE.InstancedMesh(cellGeometry(t), mat, t.N));
    t.instances.frustumCulled = false;
    const sleeve = sleeveGeometry(t);
    t.base = placed(new THREE.Mesh(sleeve, mat));
    t.tip = placed(new THREE.Mesh(sleeve, mat));
  }
}
const tipMarker = placed(new THREE.Mesh(new THREE.SphereGeometry(0.35, 16, 12),
                                        new THREE.MeshStandardMaterial({ color: 0xc62828 })));

// --- the pose ----------------------------------------------------------------------------------
const scale = (sz) => new THREE.Matrix4().makeScale(1, 1, sz);
const along = (length) => new THREE.Matrix4().makeTranslation(0, 0, length);

function pose() {
  let base = new THREE.Matrix4();
  let locked = false, yields = false;
  for (const [j, s] of segments.entries()) {
    const Z = matrix(s.Z, s.m);
    const A = matrix(s.A, s.i);
    const start = base.clone().multiply(s.Q).multiply(Z);    // the pattern start, turned by theta_M
    const next = base.clone().multiply(s.Q).multiply(Z).multiply(A).multiply(Z.clone().transpose());
    const stretch = scale(s.stretch[s.i]);
    for (const t of s.tubes) {
      const C = matrix(t.cells, s.i);
      const frame = start.clone();
      for (let k = 0; k < t.N; k++) {
        t.instances.setMatrixAt(k, frame.clone().multiply(stretch));
        frame.multiply(C);
      }
      t.instances.instanceMatrix.needsUpdate = true;
      // The uncut base: the whole of it behind the proximal segment; of a further segment, the part
      // between the previous segment's end and its own pattern (its advance q), the rest lies inside.
      const baseLength = j === 0 ? t.base_length : Math.min(s.q, t.base_length);
      t.base.visible = baseLength > 0;
      t.base.matrix.copy(start).multiply(along(-baseLength)).multiply(scale(Math.max(baseLength, 1e-9)));
      t.tip.matrix.copy(frame).multiply(scale(t.tip_length));
    }
    locked ||= (s.flags[s.i] & 1) !== 0;
    yields ||= (s.flags[s.i] & 2) !== 0;
    base = next;
  }
  return { tip: base, locked, yields };
}

const fixed = (x) => (Math.abs(x) < 5e-7 ? 0 : x).toFixed(6);

function update() {
  const { tip, locked, yields } = pose();
  const e = tip.elements;
  tipMarker.matrix.copy(tip);
  // position: the fourth column; pointing direction: the third (docs/model.md §6)
  document.getElementById("view-tip").textContent =
    "x,y,z,nx,ny,nz\n" + [e[12], e[13], e[14], e[8], e[9], e[10]].map(fixed).join(",");
  const row = [];
  for (const s of segments) row.push(s.q, s.Dp[s.i], s.thetaM[s.m]);
  document.getElementById("view-row").textContent = data.columns.join(",") + "\n" + row.join(",");
  segments.forEach((s, j) => {
    document.getElementById(`view-Dp-${j}-value`).textContent = `${s.Dp[s.i] >= 0 ? "+" : ""}${s.Dp[s.i].toFixed(2)} mm`;
    document.getElementById(`view-thetaM-${j}-value`).textContent =
      `${s.thetaM[s.m].toFixed(4)} rad (${(s.thetaM[s.m] * 180 / Math.PI).toFixed(0)}°)`;
  });
  document.getElementById("view-state").textContent = locked
    ? "A segment is driven beyond a lock: it stops bending there (catr-fab fk flags the row locked)."
    : yields ? "A segment is driven beyond its elastic stroke, where a tube yields: the pose is held at the elastic stroke, "
               + "as catr-fab fk does under its default limit."
    : "Every segment bends elastically.";
  render();
}

// --- camera, controls, size --------------------------------------------------------------------
const controls = new OrbitControls(camera, canvas);
let zMin = 0, zMax = 0;
for (const [j, s] of segments.entries()) {
  if (j === 0) zMin = -Math.max(...s.tubes.map((t) => t.base_length));
  zMax += s.q + matrix(s.A, s.i).elements[14];   // the straight length at the start pose
}
const height = Math.max(zMax - zMin, 1);
controls.target.set(0, 0, 0.5 * (zMin + zMax));
camera.position.set(0.9 * height, -1.5 * height, 0.5 * (zMin + zMax) + 0.35 * height);
controls.update();

function render() {
  renderer.render(scene, camera);
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (w === 0 || h === 0) return;
  renderer.setSize(w, h, false);
  const r = canvas.getBoundingClientRect();   // where the canvas is on the page (tests read it)
  canvas.dataset.rect = [r.left + scrollX, r.top + scrollY, r.width, r.height].map(Math.round).join(",");
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  render();
}
controls.addEventListener("change", render);
new ResizeObserver(resize).observe(canvas);

// --- controls ----------------------------------------------------------------------------------
segments.forEach((s, j) => {
  for (const [key, field] of [["Dp", "i"], ["thetaM", "m"]]) {
    const input = document.getElementById(`view-${key}-${j}`);
    input.disabled = false;
    input.addEventListener("input", () => { s[field] = Number(input.value); update(); });
  }
});
const transparent = document.getElementById("view-transparent");
transparent.disabled = false;
transparent.addEventListener("change", () => {
  for (const m of outerMaterials) {
    m.transparent = transparent.checked;
    m.opacity = transparent.checked ? 0.25 : 1;
    m.depthWrite = !transparent.checked;
    m.needsUpdate = true;
  }
  render();
});

// A pose in the address: #view:Dp_p=1.3,thetaM_d=0.5 (columns of catr-fab fk; nearest grid value).
function fromHash() {
  const hash = decodeURIComponent(location.hash);
  if (!hash.startsWith("#view:")) return false;
  for (const item of hash.slice(6).split(/[,&]/).filter(Boolean)) {
    const [name, text] = item.split("=");
    const col = data.columns.indexOf(name);
    if (col < 0 || col % 3 === 0) continue;
    const s = segments[Math.floor(col / 3)];
    const grid = col % 3 === 1 ? s.Dp : s.thetaM;
    let best = 0;
    grid.forEach((v, k) => { if (Math.abs(v - Number(text)) < Math.abs(grid[best] - Number(text))) best = k; });
    s[col % 3 === 1 ? "i" : "m"] = best;
    document.getElementById(`view-${col % 3 === 1 ? "Dp" : "thetaM"}-${Math.floor(col / 3)}`).value = String(best);
  }
  return true;
}
fromHash();
resize();
update();
window.addEventListener("hashchange", () => { if (fromHash()) update(); });
