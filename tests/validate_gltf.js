// Runs the Khronos glTF validator over the files named on the command line
// and prints one JSON array of {file, errors, warnings, messages}.
const validator = require('gltf-validator');
const fs = require('fs');
const path = require('path');

(async () => {
  const reports = [];
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: file,
      externalResourceFunction: (uri) =>
        Promise.resolve(new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri))))),
    });
    const issues = report.issues;
    reports.push({file: path.basename(file), errors: issues.numErrors, warnings: issues.numWarnings,
                  messages: issues.messages.filter((m) => m.severity < 2).slice(0, 20)});
  }
  console.log(JSON.stringify(reports));
})();
