// The 3D view of one run (three.js): robot, floor with its friction patches, footprints
// coloured by slip, the base's trail against the commanded path, a chase camera.
import {
  AmbientLight, BoxGeometry, BufferAttribute, BufferGeometry, CircleGeometry, Color, CylinderGeometry,
  DirectionalLight, Group, Line, LineBasicMaterial, LineSegments,
  Mesh, Vector2, MeshLambertMaterial, PerspectiveCamera, PlaneGeometry, Quaternion, Scene, SphereGeometry, Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { basePath, commandedPath, floorMuAt, footprints, frictionColour, slipColour } from './analysis.js';
import { worldLegPoints } from './kinematics.js';

export const BACKGROUND = 0xdfe6ee;
const UP = new Vector3(0, 1, 0);

// One WebGL context for every view: each view renders into it and copies the picture to its
// own 2D canvas, so the shaders compile once however many runs are shown side by side.
let shared = null;
function sharedRenderer() {
  if (shared === null) {
    shared = new WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    shared.debug.checkShaderErrors = false;
    shared.setPixelRatio(Math.min(2, globalThis.devicePixelRatio || 1));
  }
  return shared;
}

/** A limb between two world points: a cylinder of radius r whose axis runs from a to b. */
function placeLimb(mesh, a, b) {
  const va = new Vector3(...a);
  const vb = new Vector3(...b);
  const d = vb.clone().sub(va);
  const len = Math.max(d.length(), 1e-6);
  mesh.position.copy(va).addScaledVector(d, 0.5);
  mesh.quaternion.setFromUnitVectors(UP, d.divideScalar(len));
  mesh.scale.set(1, len, 1);
}

export class RunView {
  /** Draws `replay` into `canvas` (a <canvas>). Throws when WebGL is not available. */
  constructor(canvas, replay) {
    this.replay = replay;
    this.canvas = canvas;
    this.renderer = sharedRenderer();
    this.context = canvas.getContext('2d');
    this.scene = new Scene();
    this.scene.background = new Color(BACKGROUND);
    this.camera = new PerspectiveCamera(45, 1, 0.05, 80);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new AmbientLight(0xffffff, 1.4));
    const sun = new DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, -3, 5);
    this.scene.add(sun);

    this.buildFloor();
    this.buildRobot();
    this.buildFootprints();
    this.buildPaths();

    const p0 = replay.basePose(0).pos;
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(p0[0], p0[1], p0[2]);
    this.camera.position.set(p0[0] - 1.5, p0[1] - 2.0, p0[2] + 1.0);
    this.controls.update();
    this.followed = new Vector3(p0[0], p0[1], p0[2]);
    this.frame = -1;
  }

  buildFloor() {
    const r = this.replay;
    let xmin = Infinity; let xmax = -Infinity; let ymin = Infinity; let ymax = -Infinity;
    for (let k = 0; k < r.frames; ++k) {
      xmin = Math.min(xmin, r.value(k, 'base_x_m')); xmax = Math.max(xmax, r.value(k, 'base_x_m'));
      ymin = Math.min(ymin, r.value(k, 'base_y_m')); ymax = Math.max(ymax, r.value(k, 'base_y_m'));
    }
    const cmd = commandedPath(r);
    for (let k = 0; k < r.frames; ++k) {
      xmin = Math.min(xmin, cmd[2 * k]); xmax = Math.max(xmax, cmd[2 * k]);
      ymin = Math.min(ymin, cmd[2 * k + 1]); ymax = Math.max(ymax, cmd[2 * k + 1]);
    }
    const m = 3;
    this.bounds = { x0: Math.floor(xmin - m), x1: Math.ceil(xmax + m), y0: Math.floor(ymin - m), y1: Math.ceil(ymax + m) };
    const { x0, x1, y0, y1 } = this.bounds;
    // The floor and its patches are pushed back in depth so that the grid, footprints and paths
    // a few millimetres above them win even with a 16-bit depth buffer.
    const behind = (material, steps) => Object.assign(material, { polygonOffset: true, polygonOffsetFactor: steps, polygonOffsetUnits: 4 * steps });
    this.floorMaterial = behind(new MeshLambertMaterial({ color: new Color(...frictionColour(r.floor.effective_mu)) }), 4);
    const floor = new Mesh(new PlaneGeometry(x1 - x0, y1 - y0), this.floorMaterial);
    floor.position.set((x0 + x1) / 2, (y0 + y1) / 2, 0);
    this.scene.add(floor);
    for (const p of r.floor.patches) {
      const a = Math.max(p.x_min_m, x0);
      const b = Math.min(p.x_max_m, x1);
      if (!(b > a)) continue;
      const patch = new Mesh(new PlaneGeometry(b - a, y1 - y0), behind(new MeshLambertMaterial({ color: new Color(...frictionColour(p.effective_mu)) }), 2));
      patch.position.set((a + b) / 2, (y0 + y1) / 2, 0.0008);
      this.scene.add(patch);
    }
    // A 1 m grid of 1 m segments: long lines that run behind the camera are lost by some
    // software rasterisers' clipping.
    const seg = [];
    for (let x = x0; x <= x1; ++x) for (let y = y0; y < y1; ++y) seg.push(x, y, 0.0015, x, y + 1, 0.0015);
    for (let y = y0; y <= y1; ++y) for (let x = x0; x < x1; ++x) seg.push(x, y, 0.0015, x + 1, y, 0.0015);
    const grid = new BufferGeometry();
    grid.setAttribute('position', new BufferAttribute(new Float32Array(seg), 3));
    grid.setAttribute('color', new BufferAttribute(new Float32Array(seg.length).fill(0.5), 3));
    this.scene.add(new LineSegments(grid, new LineBasicMaterial({ vertexColors: true })));
  }

  buildRobot() {
    const rb = this.replay.robot;
    this.robot = new Group();
    const [bx, by, bz] = rb.trunk_box_m;
    this.trunk = new Mesh(new BoxGeometry(bx, by, bz), new MeshLambertMaterial({ color: 0x39424e }));
    const nose = new Mesh(new BoxGeometry(0.03, by * 0.8, bz * 0.5), new MeshLambertMaterial({ color: 0xf2b134 }));
    nose.position.set(bx / 2, 0, 0.01);
    this.trunk.add(nose);
    this.robot.add(this.trunk);
    const legColour = [0xd9534f, 0x2f7ed8, 0xe68a2e, 0x4cae4c];  // FL red, FR blue, RL orange, RR green
    this.limbs = [];
    for (let leg = 0; leg < 4; ++leg) {
      const mat = new MeshLambertMaterial({ color: legColour[leg] });
      const hipLink = new Mesh(new CylinderGeometry(rb.thigh_radius_m * 0.9, rb.thigh_radius_m * 0.9, 1, 12), mat);
      const thigh = new Mesh(new CylinderGeometry(rb.thigh_radius_m, rb.thigh_radius_m, 1, 14), mat);
      const calf = new Mesh(new CylinderGeometry(rb.calf_radius_m, rb.calf_radius_m, 1, 12), mat);
      const foot = new Mesh(new SphereGeometry(rb.foot_radius_m, 16, 12), new MeshLambertMaterial({ color: 0x222222 }));
      for (const m of [hipLink, thigh, calf, foot]) this.robot.add(m);
      this.limbs.push({ hipLink, thigh, calf, foot });
    }
    this.scene.add(this.robot);
  }

  // The scene uses two shader programs only (Lambert meshes, vertex-coloured lines): on a
  // software renderer their compilation is most of the opening time.
  buildFootprints() {
    const r = this.replay;
    this.prints = footprints(r);
    const n = Math.max(1, this.prints.length);
    const disc = new CircleGeometry(r.robot.foot_radius_m * 1.4, 14);
    const slide = new Float32Array(6 * n);
    const colours = new Float32Array(6 * n);
    this.printMeshes = this.prints.map((p, i) => {
      const c = slipColour(p.slipCm);
      const mesh = new Mesh(disc, new MeshLambertMaterial({ color: new Color(...c) }));
      mesh.position.set(p.start[0], p.start[1], 0.003);
      mesh.visible = false;
      this.scene.add(mesh);
      slide.set([p.start[0], p.start[1], 0.004, p.end[0], p.end[1], 0.004], 6 * i);
      colours.set([...c, ...c], 6 * i);
      return mesh;
    });
    this.printsShown = 0;
    const g = new BufferGeometry();
    g.setAttribute('position', new BufferAttribute(slide, 3));
    g.setAttribute('color', new BufferAttribute(colours, 3));
    this.slideLines = new LineSegments(g, new LineBasicMaterial({ vertexColors: true }));
    g.setDrawRange(0, 0);
    this.scene.add(this.slideLines);
  }

  buildPaths() {
    const r = this.replay;
    const toLine = (xy, z, rgb) => {
      const pos = new Float32Array(3 * r.frames);
      const col = new Float32Array(3 * r.frames);
      for (let k = 0; k < r.frames; ++k) {
        pos.set([xy[2 * k], xy[2 * k + 1], z], 3 * k);
        col.set(rgb, 3 * k);
      }
      const g = new BufferGeometry();
      g.setAttribute('position', new BufferAttribute(pos, 3));
      g.setAttribute('color', new BufferAttribute(col, 3));
      return g;
    };
    const lines = new LineBasicMaterial({ vertexColors: true });
    this.commanded = new Line(toLine(commandedPath(r), 0.006, [0.3, 0.3, 0.3]), lines);
    this.scene.add(this.commanded);
    this.trail = new Line(toLine(basePath(r), 0.007, [0.54, 0.17, 0.89]), lines);
    this.trail.geometry.setDrawRange(0, 1);
    this.scene.add(this.trail);
  }

  /** Puts the robot, trail, footprints and floor colour at frame k. */
  setFrame(k) {
    const r = this.replay;
    const pose = r.basePose(k);
    const q = r.joints(k);
    this.trunk.position.set(...pose.pos);
    this.trunk.quaternion.set(pose.quat[1], pose.quat[2], pose.quat[3], pose.quat[0]);
    const legs = worldLegPoints(r.robot, pose, q);
    legs.forEach((p, leg) => {
      const l = this.limbs[leg];
      placeLimb(l.hipLink, p.hip, p.thigh);
      placeLimb(l.thigh, p.thigh, p.knee);
      placeLimb(l.calf, p.knee, p.foot);
      l.foot.position.set(...p.foot);
    });
    let shown = 0;
    while (shown < this.prints.length && this.prints[shown].k0 <= k) ++shown;
    this.printMeshes.forEach((m, i) => { m.visible = i < shown; });
    this.printsShown = shown;
    // A stance still going on slides up to frame k: its line ends where the foot is now.
    this.slideLines.geometry.setDrawRange(0, 2 * shown);
    this.trail.geometry.setDrawRange(0, k + 1);
    this.floorMaterial.color.setRGB(...frictionColour(floorMuAt({ ...r.floor, patches: [] }, -Infinity, r.time(k))));
    // chase camera: keep the user's view, move it with the robot
    const now = new Vector3(pose.pos[0], pose.pos[1], 0.25);
    const d = now.clone().sub(this.followed);
    this.camera.position.add(d);
    this.controls.target.add(d);
    this.followed.copy(now);
    this.controls.update();
    this.frame = k;
  }

  render() {
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    if (w === 0 || h === 0) return;
    const ratio = this.renderer.getPixelRatio();
    const [pw, ph] = [Math.round(w * ratio), Math.round(h * ratio)];
    if (this.canvas.width !== pw || this.canvas.height !== ph) {
      this.canvas.width = pw;
      this.canvas.height = ph;
    }
    if (this.camera.aspect !== w / h) {
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
    const size = this.renderer.getSize(new Vector2());
    if (size.x !== w || size.y !== h) this.renderer.setSize(w, h, false);
    this.renderer.render(this.scene, this.camera);
    this.context.drawImage(this.renderer.domElement, 0, 0, pw, ph, 0, 0, pw, ph);
  }

  /** The pose as drawn (from the meshes): trunk position, quaternion [w, x, y, z], foot centres. */
  drawnPose() {
    const q = new Quaternion();
    this.trunk.getWorldQuaternion(q);
    const p = new Vector3();
    this.trunk.getWorldPosition(p);
    const feet = this.limbs.map((l) => {
      const v = new Vector3();
      l.foot.getWorldPosition(v);
      return [v.x, v.y, v.z];
    });
    return { frame: this.frame, t_s: this.replay.time(this.frame), base: [p.x, p.y, p.z], quat: [q.w, q.x, q.y, q.z], feet, footprints: this.printsShown };
  }

  /** 'chase': behind and beside the robot; 'top': 16 m above it, the paths and the drift in view. */
  setCameraMode(mode) {
    const t = this.controls.target;
    if (mode === 'top') this.camera.position.set(t.x, t.y - 0.01, t.z + 16);
    else this.camera.position.set(t.x - 1.5, t.y - 2.0, t.z + 0.75);
    this.controls.update();
  }

  setRobotVisible(visible) {
    this.robot.visible = visible;
  }
}
