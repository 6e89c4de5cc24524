// elbow lab: the arm editor. The form reads and writes the arm losslessly (every number as
// the shortest text that reads back to the same double); com and inertia left to a uniform
// rod's defaults follow the mass and length (the server fills them in); an error is shown
// next to its field, and the field goes back to the arm the server holds.
import { $, lab, request, tomlNum, tomlPair } from "/assets/lab.js";

// The form's field for each line of the arm TOML last written (the server's errors name a
// line: "arm:LINE:COL: ...").
let armLines = [];
const LINK_FIELDS = { mass: "mass", length: "length", com: "com", inertia: "inertia", joint_inertia: "inertia" };
export function armToml(prefix) {
  const a = readArmFields();
  const t = [], fields = [];
  const put = (line, field) => { t.push(line); fields.push(field); };
  put(`${prefix ? "[arm]\n" : ""}gravity = ${tomlNum(a.gravity)}`, "gravity");
  put(`friction = ${tomlPair(a.friction)}`, "b1");
  if (a.torque_limit !== null) put(`torque_limit = ${tomlPair(a.torque_limit)}`, "torque-limit");
  put(`actuated = [${a.actuated.join(", ")}]`, "actuated");
  put(`coulomb = ${tomlPair(a.coulomb)}`, "c1"); put(`coulomb_speed = ${tomlNum(a.coulomb_speed)}`, "cv");
  put(`coulomb_time = ${tomlNum(a.coulomb_time)}`, "ct");
  put(`rotor_inertia = ${tomlPair(a.rotor_inertia)}`, "ir1"); put(`gear_ratio = ${tomlPair(a.gear_ratio)}`, "n1");
  for (const [p, k] of [["l1", "link1"], ["l2", "link2"]]) {
    put(`[${prefix ? "arm." : ""}${k}]`, `${p}-mass`);
    // A field left to its default (empty, "auto") is not written: the server fills it in.
    for (const [f, v] of Object.entries(a[k])) put(`${f} = ${tomlNum(v)}`, `${p}-${LINK_FIELDS[f]}`);
  }
  if (!prefix) armLines = fields;
  return t.join("\n") + "\n";
}
export function readArmFields() {
  const v = (id) => {
    const x = parseFloat($(id).value);
    if (!Number.isFinite(x)) throw fieldError(id, `arm: ${id} = "${$(id).value}" is not a number`);
    return x;
  };
  // The inertia goes under the key the link's "about" selector names (`inertia` about the
  // centre of mass, `joint_inertia` about the joint): the server's own shape for an arm.
  // A com or inertia left to its default (empty, after its mass or length changed) is left
  // out: the server puts the uniform rod's there.
  const auto = (id) => lab.derived[id] && $(id).value.trim() === "";
  const link = (p) => {
    const l = { mass: v(p + "-mass"), length: v(p + "-length") };
    if (!auto(p + "-com")) l.com = v(p + "-com");
    if (!auto(p + "-inertia")) l[$(p + "-about").value] = v(p + "-inertia");
    return l;
  };
  // An empty torque limit is "no limit"; one number limits both joints, two ("50, 2") one
  // each; anything else is named as not a number (the server checks the values).
  const lim = $("torque-limit").value.trim();
  const parts = lim.split(",").map((x) => x.trim());
  const limit = parts.map((x) => Number(x));
  if (lim !== "" && (parts.length > 2 || parts.some((x) => x === "") || !limit.every(Number.isFinite)))
    throw fieldError("torque-limit", `arm: torque-limit = "${$("torque-limit").value}" is not a number (or two, for the two joints)`);
  return {
    gravity: v("gravity"), link1: link("l1"), link2: link("l2"),
    friction: [v("b1"), v("b2")],
    coulomb: [v("c1"), v("c2")], coulomb_speed: v("cv"), coulomb_time: v("ct"),
    rotor_inertia: [v("ir1"), v("ir2")], gear_ratio: [v("n1"), v("n2")],
    torque_limit: lim === "" ? null : limit.length === 1 ? [limit[0], limit[0]] : limit,
    actuated: $("actuated").value.split(",").map((x) => x === "true"),
  };
}
export function fillArmFields(a) {
  $("gravity").value = a.gravity;
  const fr = a.friction || [0, 0];
  $("b1").value = fr[0]; $("b2").value = fr[1];
  // Every number as the shortest text that reads back to it: the arm the page sends is the
  // arm the server holds, to the last bit (a rounded inertia changed runs by 0.1 rad).
  const lim = a.torque_limit;
  $("torque-limit").value = !lim ? "" : lim[0] === lim[1] ? String(lim[0]) : `${lim[0]}, ${lim[1]}`;
  $("actuated").value = (a.actuated || [true, true]).join(",");
  const pairOf = (x, d) => x || [d, d];
  const [c, ir, n] = [pairOf(a.coulomb, 0), pairOf(a.rotor_inertia, 0), pairOf(a.gear_ratio, 1)];
  $("c1").value = String(c[0]); $("c2").value = String(c[1]); $("cv").value = String(a.coulomb_speed || 0.01);
  $("ct").value = String(a.coulomb_time || 0);
  $("ir1").value = String(ir[0]); $("ir2").value = String(ir[1]); $("n1").value = String(n[0]); $("n2").value = String(n[1]);
  for (const [p, k] of [["l1", "link1"], ["l2", "link2"]]) {
    for (const f of ["mass", "length", "com"]) $(`${p}-${f}`).value = String(a[k][f]);
    // Shown as given: about the joint for an identified arm, else about the centre of mass.
    const about = "joint_inertia" in a[k] ? "joint_inertia" : "inertia";
    $(`${p}-about`).value = about;
    $(`${p}-inertia`).value = String(a[k][about]);
    // Which of com and inertia are a uniform rod's defaults (the arm file's, when they are
    // not given): those follow a new mass or length; a value the user typed stays.
    const { mass, length, com } = a[k];
    lab.derived[`${p}-com`] = com === length / 2;
    lab.derived[`${p}-inertia`] = about === "inertia" && a[k].inertia === (mass * length * length) / 12;
  }
  for (const id of ["l1-com", "l1-inertia", "l2-com", "l2-inertia"]) {
    $(id).classList.toggle("auto", !!lab.derived[id]);
    $(id).placeholder = lab.derived[id] ? "auto" : "";
  }
}
// A mass or length edited: the defaults it set are recomputed (by the server, on apply).
export function onArmInput(ev) {
  const id = ev.target.id, m = /^(l[12])-(mass|length|com|inertia|about)$/.exec(id);
  if (!m) return;
  const [, p, f] = m;
  if (f === "com" || f === "inertia") { lab.derived[id] = false; $(id).classList.remove("auto"); return; }
  if (f === "about") { lab.derived[`${p}-inertia`] = false; return; }
  for (const g of ["com", "inertia"]) if (lab.derived[`${p}-${g}`]) $(`${p}-${g}`).value = "";
}
function fieldError(id, message) { const e = new Error(message); e.field = id; return e; }
// An error shown next to its field; the field goes back to the value of the arm the server
// holds (the other edits stay, as typed).
const ARM_FORM = ["gravity", "b1", "b2", "c1", "c2", "cv", "ir1", "ir2", "n1", "n2", "actuated", "torque-limit",
  ...["l1", "l2"].flatMap((p) => ["mass", "length", "com", "inertia", "about"].map((f) => `${p}-${f}`))];
function revertField(id) {
  if (!lab.serverArm) return;
  const kept = Object.fromEntries(ARM_FORM.map((f) => [f, $(f).value]));
  const derived = { ...lab.derived };
  fillArmFields(lab.serverArm);
  const held = $(id).value, heldAbout = id.endsWith("-inertia") ? $(id.replace("inertia", "about")).value : null;
  for (const f of ARM_FORM) $(f).value = kept[f];
  for (const k in derived) if (k !== id) lab.derived[k] = derived[k];
  $(id).value = held;
  if (heldAbout) $(id.replace("inertia", "about")).value = heldAbout;
}
function showFieldError(id, message) {
  clearFieldError();
  revertField(id);
  const el = $("arm-error"), field = $(id);
  el.textContent = message;
  el.hidden = false;
  el.dataset.field = id;
  field.classList.add("bad");
  field.setAttribute("aria-invalid", "true");
  field.after(el);
}
function clearFieldError() {
  const el = $("arm-error");
  if (el.dataset.field && $(el.dataset.field)) { $(el.dataset.field).classList.remove("bad"); $(el.dataset.field).removeAttribute("aria-invalid"); }
  el.hidden = true; el.textContent = ""; el.dataset.field = "";
}
export function applyArm() {
  let toml;
  try { toml = armToml(false); }
  catch (e) {
    $("status").textContent = e.message;
    if (e.field) showFieldError(e.field, e.message);
    return Promise.resolve(null);
  }
  const lines = armLines;
  // The server answers with `state`, then `arm` (the arm it now holds), or an error that
  // names the line: shown next to that line's field.
  return request({ cmd: "arm", toml }, "arm").then((m) => {
    if (m && m.type === "arm") {
      lab.armToml = toml;
      clearFieldError();
      // The defaults the server filled in, shown (and the form's other values stay as typed).
      const held = m.arm;
      for (const [p, k] of [["l1", "link1"], ["l2", "link2"]]) {
        if ($(`${p}-com`).value.trim() === "") $(`${p}-com`).value = String(held[k].com);
        if ($(`${p}-inertia`).value.trim() === "") {
          const about = "joint_inertia" in held[k] ? "joint_inertia" : "inertia";
          $(`${p}-about`).value = about;
          $(`${p}-inertia`).value = String(held[k][about]);
        }
      }
    } else if (m && m.type === "error") {
      const at = /^arm:(\d+):\d+:\s*(.*)$/.exec(m.message);
      const field = at ? lines[parseInt(at[1], 10) - 1] : null;
      if (field) showFieldError(field, `${at[2]} (not applied: the arm is as before)`);
    }
    return m;
  });
}

