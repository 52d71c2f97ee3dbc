-- The motion commands as a user sees them: progress, :DcmlCancel, errors, a plot that cannot be opened. Opens a
-- model, runs what DCML_TEST_SPEC (JSON) asks and writes what it saw as JSON (tests/test_editors_nvim.py asserts):
--   { file, out, line, timeout_ms,
--     plan_cancel = "tight.toml",               -- :DcmlPlan it, :DcmlCancel once the planner reports progress
--     typo = "typo.toml",                       -- :DcmlSimulate it: the server refuses it
--     track = true,                             -- :DcmlTrack with the scenario of the server's Track lens
--     open_failing = "bin", open_none = "bin" } -- :DcmlSimulate with PATH = a failing xdg-open, then no viewer
local harness = dofile(vim.fn.fnamemodify(debug.getinfo(1, "S").source:sub(2), ":h") .. "/harness.lua")(60000)
local spec, timeout, report = harness.spec, harness.timeout, harness.report
local finish, result_text = harness.finish, harness.result_text
local dcml = require("dcml")
report.opened = {}
dcml.config.open_image = function(path) -- no viewer on the test machine, unless a step asks for one
  table.insert(report.opened, path)
end


-- What the plugin says (vim.notify, as notification plugins see it) and echoes without keeping it.
report.notes, report.echoes, report.progress_events = {}, {}, {}
local notify = vim.notify
vim.notify = function(message, level, opts)
  table.insert(report.notes, { message = message, level = level or vim.log.levels.INFO })
  return notify(message, level, opts)
end
local echo = vim.api.nvim_echo
vim.api.nvim_echo = function(chunks, history, opts)
  if not history then
    table.insert(report.echoes, chunks[1] and chunks[1][1] or "")
  end
  return echo(chunks, history, opts)
end
-- The events a progress plugin (fidget.nvim) listens to.
local function progress_event(kind)
  table.insert(report.progress_events, kind or "?")
end
if vim.fn.has("nvim-0.10") == 1 then
  vim.api.nvim_create_autocmd("LspProgress", {
    callback = function(event)
      local value = event.data and event.data.params and event.data.params.value
      progress_event(type(value) == "table" and value.kind or nil)
    end,
  })
else
  vim.api.nvim_create_autocmd("User", {
    pattern = "LspProgressUpdate",
    callback = function()
      progress_event("update")
    end,
  })
end

local function count(t)
  local n = 0
  for _ in pairs(t) do
    n = n + 1
  end
  return n
end

local function notes_matching(pattern)
  local found = {}
  for _, note in ipairs(report.notes) do
    if note.message:find(pattern) then
      table.insert(found, note)
    end
  end
  return found
end


local ok, err = xpcall(function()
  vim.cmd("edit " .. vim.fn.fnameescape(spec.file))
  local buf = vim.api.nvim_get_current_buf()
  report.attached = vim.wait(timeout, function()
    return #dcml.clients(buf) > 0
  end, 20)
  vim.api.nvim_win_set_cursor(0, { spec.line or 1, 0 })

  if spec.plan_cancel then
    vim.cmd("DcmlPlan " .. vim.fn.fnameescape(spec.plan_cancel))
    report.running_at_start = count(dcml.running)
    -- The planner is at work once it reports its propagations.
    vim.wait(timeout, function()
      local status = dcml.status()
      if status:find("propagations") then
        report.status_while_planning = status
        return true
      end
      return false
    end, 50)
    vim.cmd("DcmlCancel")
    report.plan_text = result_text("dcml-result://dcml.plan")
    report.running_after = count(dcml.running)
    report.status_after = dcml.status()
  end

  if spec.typo then
    vim.cmd("DcmlSimulate " .. vim.fn.fnameescape(spec.typo))
    vim.wait(timeout, function()
      for _, note in ipairs(report.notes) do
        if note.level == vim.log.levels.ERROR then
          return true
        end
      end
      return false
    end, 50)
    vim.wait(1000, function() -- anything said twice would come now
      return false
    end, 50)
    report.running_after_error = count(dcml.running)
  end

  if spec.track then
    vim.cmd("DcmlTrack")
    report.track_text = result_text("dcml-result://dcml.track")
  end

  if spec.open_failing then
    dcml.config.open_image = nil
    local path = vim.env.PATH
    vim.env.PATH = spec.open_failing
    vim.cmd("DcmlSimulate")
    report.simulate_text = result_text("dcml-result://dcml.simulate")
    vim.wait(10000, function() -- the viewer fails at once
      return #notes_matching("could not open the plot") >= 1
    end, 50)
    vim.env.PATH = spec.open_none
    vim.cmd("DcmlSimulate")
    vim.wait(timeout, function()
      return #notes_matching("could not open the plot") >= 2 or #notes_matching("Simulate DifferentialDrive…") > 2
    end, 50)
    vim.env.PATH = path
  end
end, debug.traceback)

if not ok then
  report.lua_error = err
  finish(3)
else
  finish(0)
end
