// The imp VS Code extension: starts `imp lsp` (the path from the `imp.server.path` setting) for
// .imp files. Highlighting comes from syntaxes/imp.tmLanguage.json.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("imp").get("server.path", "imp");
  client = new LanguageClient(
    "imp",
    "imp language server",
    { command, args: ["lsp"] },
    {
      documentSelector: [{ scheme: "file", language: "imp" }],
      synchronize: { fileEvents: vscode.workspace.createFileSystemWatcher("**/*.urdf") },
    }
  );
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
