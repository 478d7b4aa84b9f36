// Headless screenshot of a page after a real-time wait: node shot.mjs URL OUT.png SECONDS
// Needs playwright-core (npm) and Debian's chromium.
import { chromium } from "playwright-core";

const [url, out, seconds] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
});
const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
await page.goto(url);
await page.waitForTimeout(1000 * Number(seconds || 60));
await page.screenshot({ path: out });
await browser.close();
