-- Opens a DCML file, waits for dcml-lsp's diagnostics, asks for hover and completion, and writes what it saw as
-- JSON (the pytest test asserts on it). DCML_TEST_SPEC (JSON):
--   { file, out, hover = {line, character}, completion = {line, character}, timeout_ms }
local harness = dofile(vim.fn.fnamemodify(debug.getinfo(1, "S").source:sub(2), ":h") .. "/harness.lua")(20000)
local spec, timeout, report = harness.spec, harness.timeout, harness.report
local finish, result_text = harness.finish, harness.result_text

local ok, err = xpcall(function()
  vim.cmd("edit " .. vim.fn.fnameescape(spec.file))
  local buf = vim.api.nvim_get_current_buf()
  report.filetype = vim.bo[buf].filetype
  report.uses_lsp_start = vim.lsp.start ~= nil

  -- Attached, then the server's diagnostics.
  report.attached = vim.wait(timeout, function()
    return #require("dcml").clients(buf) > 0
  end, 20)
  report.got_diagnostics = vim.wait(timeout, function()
    return #vim.diagnostic.get(buf) > 0
  end, 20)
  report.diagnostics = {}
  for _, d in ipairs(vim.diagnostic.get(buf)) do
    table.insert(report.diagnostics, {
      lnum = d.lnum, col = d.col, end_lnum = d.end_lnum, end_col = d.end_col,
      severity = d.severity, message = d.message, source = d.source,
      code = d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code),
    })
  end
  local clients = require("dcml").clients(buf)
  report.clients = #clients
  report.root_dir = clients[1] and clients[1].config.root_dir

  local uri = vim.uri_from_bufnr(buf)
  local function request(method, position)
    local params = { textDocument = { uri = uri }, position = position }
    local answers, request_err = vim.lsp.buf_request_sync(buf, method, params, timeout)
    if not answers then
      return { error = tostring(request_err) }
    end
    for _, answer in pairs(answers) do
      if answer.err then
        return { error = answer.err.message or vim.inspect(answer.err) }
      end
      return { result = answer.result }
    end
    return { error = "no answer" }
  end

  local hover = request("textDocument/hover", spec.hover)
  report.hover_error = hover.error
  if hover.result and hover.result.contents then
    local contents = hover.result.contents
    report.hover = type(contents) == "string" and contents or contents.value or vim.inspect(contents)
  end

  local completion = request("textDocument/completion", spec.completion)
  report.completion_error = completion.error
  report.completion = {}
  if completion.result then
    local items = completion.result.items or completion.result
    for _, item in ipairs(items) do
      table.insert(report.completion, { label = item.label, kind = item.kind })
    end
  end

  -- A second file in the same folder shares the client (one client per root).
  if spec.second_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.second_file))
    local second = vim.api.nvim_get_current_buf()
    vim.wait(timeout, function()
      return #require("dcml").clients(second) > 0
    end, 20)
    local other = require("dcml").clients(second)
    report.second_client_same = other[1] ~= nil and clients[1] ~= nil and other[1].id == clients[1].id
  end

  -- Code generation shown by :DcmlPreview, on a file without errors.
  if spec.preview_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.preview_file))
    local buf = vim.api.nvim_get_current_buf()
    vim.wait(timeout, function()
      return #require("dcml").clients(buf) > 0
    end, 20)
    vim.cmd("DcmlPreview python")
    local preview
    vim.wait(timeout, function()
      for _, b in ipairs(vim.api.nvim_list_bufs()) do
        if vim.api.nvim_buf_get_name(b):find("dcml-preview://", 1, true) then
          preview = b
          return true
        end
      end
      return false
    end, 20)
    if preview then
      report.preview_filetype = vim.bo[preview].filetype
      report.preview_text = table.concat(vim.api.nvim_buf_get_lines(preview, 0, -1, false), "\n")
    end
  end

  -- The server's one "Generate…" lens, run as a user runs it (vim.lsp.codelens.run on the model's line): the user
  -- picks it among the line's lenses, then a target among its `targets` (spec.lens_target), and that is generated.
  if spec.lens_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.lens_file))
    local buf = vim.api.nvim_get_current_buf()
    vim.wait(timeout, function()
      return #require("dcml").clients(buf) > 0
    end, 20)
    local function generate_lens()
      for _, lens in ipairs(vim.lsp.codelens.get(buf) or {}) do
        if lens.command and lens.command.command == "dcml.generate" then
          return lens
        end
      end
    end
    for _ = 1, math.ceil(timeout / 500) do
      vim.lsp.codelens.refresh()
      if vim.wait(500, function()
        return generate_lens() ~= nil
      end, 20) then
        break
      end
    end
    local lens = generate_lens()
    report.lens_title = lens and lens.command.title
    report.lens_picks = {}
    vim.ui.select = function(items, opts, on_choice) -- what the user is offered, and what they pick
      local shown = {}
      for _, item in ipairs(items) do
        table.insert(shown, opts.format_item and opts.format_item(item) or item)
      end
      table.insert(report.lens_picks, { prompt = opts.prompt, items = shown })
      for i, label in ipairs(shown) do
        if label == "Generate…" or label == spec.lens_target then
          return on_choice(items[i], i)
        end
      end
      on_choice(nil, nil)
    end
    report.lens_notes = {}
    local notify = vim.notify
    vim.notify = function(message, level, opts)
      table.insert(report.lens_notes, message)
      return notify(message, level, opts)
    end
    if lens then
      vim.api.nvim_win_set_cursor(0, { lens.range.start.line + 1, 0 })
      vim.lsp.codelens.run()
      vim.wait(timeout, function()
        return #report.lens_notes > 0
      end, 20)
    end
    vim.notify = notify
  end

  -- The code actions a user is offered (vim.lsp.buf.code_action()) with the cursor at each of spec.actions_at, once
  -- the server's diagnostics are in: their titles, or the notice that there are none.
  if spec.actions_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.actions_file))
    local buf = vim.api.nvim_get_current_buf()
    vim.wait(timeout, function()
      return #require("dcml").clients(buf) > 0 and #vim.diagnostic.get(buf) > 0
    end, 20)
    report.actions_diagnostics = {}
    for _, d in ipairs(vim.diagnostic.get(buf)) do
      local code = d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code)
      table.insert(report.actions_diagnostics, { code = code, lnum = d.lnum, col = d.col })
    end
    local select, notify = vim.ui.select, vim.notify
    report.actions = {}
    for _, at in ipairs(spec.actions_at) do
      local offered
      vim.ui.select = function(items, opts, on_choice)
        offered = {}
        for _, item in ipairs(items) do
          table.insert(offered, opts.format_item and opts.format_item(item) or tostring(item))
        end
        on_choice(nil, nil)
      end
      vim.notify = function(message, level, opts)
        if message:find("No code actions") then
          offered = {}
        end
        return notify(message, level, opts)
      end
      vim.api.nvim_win_set_cursor(0, { at.line + 1, at.character })
      vim.lsp.buf.code_action()
      vim.wait(timeout, function()
        return offered ~= nil
      end, 20)
      table.insert(report.actions, offered or vim.NIL)
    end
    vim.ui.select, vim.notify = select, notify
  end

  -- :DcmlSimulate and :DcmlAnalyze on a model a scenario names: the summary in a scratch buffer, the plot opened.
  if spec.motion_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.motion_file))
    local buf = vim.api.nvim_get_current_buf()
    vim.wait(timeout, function()
      return #require("dcml").clients(buf) > 0
    end, 20)
    report.opened = {}
    require("dcml").config.open_image = function(path)
      table.insert(report.opened, path)
    end
    vim.api.nvim_win_set_cursor(0, { spec.motion_line or 1, 0 })
    vim.cmd("DcmlSimulate")
    report.simulate_text = result_text("dcml-result://dcml.simulate")
    vim.cmd("DcmlAnalyze theta=0.5")
    report.analyze_text = result_text("dcml-result://dcml.analyze")
    if spec.plan then -- the scenario comes from the server's Plan lens
      vim.cmd("DcmlPlan")
      report.plan_text = result_text("dcml-result://dcml.plan")
    end
    report.result_windows = #vim.api.nvim_list_wins()
  end
end, debug.traceback)

if not ok then
  report.lua_error = err
  finish(3)
else
  finish(0)
end
