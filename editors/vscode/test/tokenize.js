// Tokenizes a script with the imp TextMate grammar through vscode-textmate and vscode-oniguruma
// (the tokenizer VS Code itself uses) and checks that keywords, units, numbers, strings, comments
// and lint codes get their scopes. Usage: node tokenize.js GRAMMAR.json SCRIPT.imp
// Prints one JSON line (counts per scope, and the failures) and exits 1 on a failure.
const fs = require("fs");
const path = require("path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

// Several scripts may be given (a script and the files it includes): their lines are read in turn.
const [grammarPath, ...scriptPaths] = process.argv.slice(2);
const wasm = fs.readFileSync(path.join(__dirname, "node_modules/vscode-oniguruma/release/onig.wasm")).buffer;

async function main() {
  await oniguruma.loadWASM(wasm);
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (p) => new oniguruma.OnigScanner(p),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async () => vsctm.parseRawGrammar(fs.readFileSync(grammarPath, "utf8"), grammarPath),
  });
  const grammar = await registry.loadGrammar("source.imp");
  const lines = scriptPaths.flatMap((p) => fs.readFileSync(p, "utf8").split("\n"));
  const tokens = [];
  let state = vsctm.INITIAL;
  lines.forEach((line, i) => {
    const r = grammar.tokenizeLine(line, state);
    for (const t of r.tokens) {
      tokens.push({ line: i + 1, start: t.startIndex, text: line.slice(t.startIndex, t.endIndex), scopes: t.scopes });
    }
    state = r.ruleStack;
  });
  const failures = [];
  const scopeOf = (t) => t.scopes[t.scopes.length - 1];
  // Each expectation: the text of a token, the line it is on (a substring), and its scope.
  const expect = (text, onLine, scope) => {
    const hits = tokens.filter((t) => t.text.trim() === text && lines[t.line - 1].includes(onLine));
    if (hits.length === 0) {
      failures.push(`no token \`${text}\` on a line with \`${onLine}\``);
    } else if (!hits.some((t) => t.scopes.some((s) => s.startsWith(scope)))) {
      failures.push(`\`${text}\` (${onLine}) has ${hits.map(scopeOf).join(", ")}, not ${scope}`);
    }
  };
  expect("robot", "robot baxter", "keyword.control.imp");
  expect("phase", "phase home", "keyword.control.imp");
  expect("home", "phase home", "entity.name.imp");
  expect("move", "move hold_l.reference to start_l", "keyword.control.imp");
  expect("min_jerk", "move hold_l.reference to start_l", "keyword.control.imp");
  expect("N/m", "stiffness 40 N/m", "keyword.other.unit.imp");
  expect("40", "stiffness 40 N/m", "constant.numeric.imp");
  expect("kg*m^2", "armature left", "keyword.other.unit.imp");
  expect("1.25", "amplitude 7 cm at 1.25 Hz", "constant.numeric.imp");
  expect("Hz", "amplitude 7 cm at 1.25 Hz", "keyword.other.unit.imp");
  expect("cartesian", "element hold_l", "support.type.element-kind.imp");
  expect("\"", "package://hpp-baxter", "string.quoted.double.imp");
  expect("package://hpp-baxter/urdf/baxter.urdf", "package://hpp-baxter", "string.quoted.double.imp");
  expect("imp::near-unstable", "allow(imp::near-unstable)", "constant.other.lint-code.imp");
  // Words inside a comment are comment, not keywords.
  const comments = tokens.filter((t) => lines[t.line - 1].trimStart().startsWith("#"));
  const leaked = comments.filter((t) => t.text.trim() !== "" && !t.scopes.some((s) => s.startsWith("comment.line.number-sign.imp")));
  if (comments.length === 0) failures.push("no comment line tokenized");
  if (leaked.length > 0) failures.push(`comment tokens outside the comment scope: ${JSON.stringify(leaked.slice(0, 3))}`);
  // No number-like name part (`q0_l`, `kx_500`) is a number.
  const bad = tokens.filter((t) => scopeOf(t) === "constant.numeric.imp" && t.start > 0 && /[A-Za-z_]/.test(lines[t.line - 1][t.start - 1]));
  if (bad.length > 0) failures.push(`digits inside names scoped as numbers: ${JSON.stringify(bad.slice(0, 3))}`);
  const counts = {};
  for (const t of tokens) counts[scopeOf(t)] = (counts[scopeOf(t)] || 0) + 1;
  console.log(JSON.stringify({ tokens: tokens.length, counts, failures }));
  process.exit(failures.length === 0 ? 0 : 1);
}

main().catch((e) => {
  console.log(JSON.stringify({ failures: [String(e && e.stack ? e.stack : e)] }));
  process.exit(1);
});
