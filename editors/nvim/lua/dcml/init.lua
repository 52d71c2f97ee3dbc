-- DCML for Neovim: starts the dcml-lsp language server for `dcml` buffers through the built-in client.
--
--   require("dcml").setup({})            -- defaults: cmd = { "dcml-lsp", "--stdio" }
--
-- Works on Neovim 0.7 (vim.lsp.start_client + vim.lsp.buf_attach_client, one client per root folder)
-- and on Neovim 0.8 and later (vim.lsp.start, which reuses a client with the same name and root).
-- Commands: :DcmlGenerate [target], :DcmlPreview [target] (java, python, c, cpp, casadi), :DcmlRestart,
-- :DcmlSimulate [scenario], :DcmlPlan [scenario], :DcmlTrack [scenario], :DcmlAnalyze [NAME=VALUE…] (summary in dcml-result://…, plot opened),
-- :DcmlCancel (stops the running motion commands: a plan answers with its best path so far).
local M = {}

local TARGETS = { "java", "python", "c", "cpp", "casadi" }
-- How to install the language server (the same words as dcml/lsp/install.py; dcml is not on PyPI).
M.INSTALL_HINT = "pip install -e '.[lsp]' in a clone of the dcml repository; or pip install '<dcml wheel file>[lsp]'; or pip install 'dcml[lsp] @ git+<repository URL>'"
local uv = vim.uv or vim.loop

M.defaults = {
  -- The server's command line; for a virtual environment, e.g. { "/path/to/.venv/bin/dcml-lsp", "--stdio" }.
  cmd = { "dcml-lsp", "--stdio" },
  filetypes = { "dcml" },
  -- The workspace root is the nearest folder above the file with one of these; else the file's folder.
  root_markers = { ".git", "pyproject.toml", ".pre-commit-config.yaml" },
  -- Sent to the server (workspace/configuration, section `dcml`): targets, outputDirectory, diagnostics.debounce,
  -- inlayHints.enabled, codeLens.enabled.
  settings = { dcml = {} },
  init_options = nil,
  capabilities = nil,
  on_attach = nil,
  name = "dcml",
  -- How the motion commands' plots are opened: nil (vim.ui.open, else xdg-open/open), a function(path), or false.
  open_image = nil,
  -- The server's progress of a motion command: true (in the message area, not kept in :messages), "notify"
  -- (vim.notify), false (nothing; e.g. with fidget.nvim, which reads the LspProgress events). M.status() for a
  -- statusline either way.
  progress = true,
}

M.config = vim.deepcopy(M.defaults)

-- Neovim 0.7: client ids by root folder (0.8+ lets vim.lsp.start reuse clients).
local clients_by_root = {}
local warned_missing = false

local function notify(message, level)
  vim.notify("dcml: " .. message, level or vim.log.levels.INFO)
end

-- JSON-RPC's RequestCancelled (motion_contract.REQUEST_CANCELLED).
local REQUEST_CANCELLED = -32800

--- The server's message of a failed request, on one line (nil for none).
function M.error_message(err)
  local message = type(err) == "table" and err.message or err
  if type(message) ~= "string" then
    return nil
  end
  message = vim.trim(message:gsub("%s*\n%s*", " "))
  return message ~= "" and message or nil
end

-- A failed request: the server's message once, as it wrote it ("dcml.plan failed: …" keeps no second prefix).
local function report_error(err, what)
  local message = M.error_message(err) or (what .. " failed")
  if type(err) == "table" and err.code == REQUEST_CANCELLED then
    notify(message)
  elseif message:match("^dcml[%.%s:]") then
    vim.notify(message, vim.log.levels.ERROR)
  else
    notify(message, vim.log.levels.ERROR)
  end
end

-- Progress the server reports ($/progress), by token: { title, message, percentage }.
local progress = {}
local last_progress_text

--- The motion commands' progress as one line ("Plan Robot 40% rrt: 1200 propagations"), "" when none runs.
function M.status()
  local parts = {}
  for _, p in pairs(progress) do
    local text = p.title or ""
    if p.percentage then
      text = text .. (" %d%%"):format(p.percentage)
    end
    if p.message and p.message ~= "" then
      text = text .. " " .. p.message
    end
    table.insert(parts, text)
  end
  table.sort(parts)
  return table.concat(parts, "; ")
end

local function show_progress()
  local text = M.status()
  if text == "" or text == last_progress_text or not M.config.progress then
    return
  end
  last_progress_text = text
  if M.config.progress == "notify" then
    notify(text)
  else -- the message area only: a long plan would fill :messages
    vim.api.nvim_echo({ { "dcml: " .. text } }, false, {})
  end
end

-- $/progress: Neovim's own handler first (client.progress / client.messages, the LspProgress autocommand on 0.10+,
-- User LspProgressUpdate before: what fidget-style plugins read), then the plugin's own display.
local function progress_handler(err, result, ctx, config)
  local default = vim.lsp.handlers["$/progress"]
  local answer = default and default(err, result, ctx, config)
  local value = type(result) == "table" and result.value
  if type(value) == "table" and value.kind then
    local token = result.token
    if value.kind == "begin" then
      progress[token] = { title = value.title, message = value.message, percentage = value.percentage }
    elseif value.kind == "report" and progress[token] then
      progress[token].message = value.message or progress[token].message
      progress[token].percentage = value.percentage or progress[token].percentage
    elseif value.kind == "end" then
      progress[token] = nil
    end
    show_progress()
    if vim.tbl_isempty(progress) then
      last_progress_text = nil
    end
  end
  return answer
end

local function exists(path)
  return uv.fs_stat(path) ~= nil
end

local function dirname(path)
  return vim.fn.fnamemodify(path, ":h")
end

--- The root folder of a buffer: the nearest folder with a root marker, else the file's folder.
function M.root_dir(bufnr, markers)
  local name = vim.api.nvim_buf_get_name(bufnr)
  local start = name ~= "" and dirname(vim.fn.fnamemodify(name, ":p")) or uv.cwd()
  local folder = start
  while folder and folder ~= "" do
    for _, marker in ipairs(markers or M.config.root_markers) do
      if exists(folder .. "/" .. marker) then
        return folder
      end
    end
    local parent = dirname(folder)
    if parent == folder then
      break
    end
    folder = parent
  end
  return start
end

local function client_config(root)
  local cfg = M.config
  return {
    name = cfg.name,
    cmd = cfg.cmd,
    root_dir = root,
    workspace_folders = { { uri = vim.uri_from_fname(root), name = root } },
    settings = cfg.settings,
    init_options = cfg.init_options,
    capabilities = cfg.capabilities or vim.lsp.protocol.make_client_capabilities(),
    on_attach = cfg.on_attach,
    handlers = {
      ["$/progress"] = progress_handler,
      -- The motion commands' plots are opened by show_result (as images, not as SVG text in a buffer).
      ["window/showDocument"] = function(err, result, ctx, config)
        if result and M.is_motion_plot(result.uri) then
          return { success = true }
        end
        local default = vim.lsp.handlers["window/showDocument"]
        return default and default(err, result, ctx, config) or { success = false }
      end,
    },
  }
end

--- Starts (or reuses) the server for a buffer and attaches it; returns the client id, or nil.
function M.start(bufnr)
  bufnr = (bufnr == nil or bufnr == 0) and vim.api.nvim_get_current_buf() or bufnr
  local cmd = M.config.cmd
  if type(cmd) ~= "table" or vim.fn.executable(cmd[1]) ~= 1 then
    if not warned_missing then
      warned_missing = true
      local message = ("the language server `%s` was not found. Install it (" .. M.INSTALL_HINT .. ") or pass its "
        .. 'path: require("dcml").setup({ cmd = { "/path/to/dcml-lsp", "--stdio" } })'):format(tostring(cmd and cmd[1]))
      -- Scheduled: an error raised inside the FileType autocommand would abort the `:edit` that opened the file.
      vim.schedule(function()
        notify(message, vim.log.levels.ERROR)
      end)
    end
    return nil
  end
  local root = M.root_dir(bufnr)
  if vim.lsp.start then -- Neovim 0.8 and later
    return vim.lsp.start(client_config(root), { bufnr = bufnr })
  end
  local id = clients_by_root[root]
  local client = id and vim.lsp.get_client_by_id(id)
  if not client or client.is_stopped() then
    id = vim.lsp.start_client(client_config(root))
    if not id then
      notify("could not start " .. table.concat(cmd, " "), vim.log.levels.ERROR)
      return nil
    end
    clients_by_root[root] = id
  end
  vim.lsp.buf_attach_client(bufnr, id)
  if vim.bo[bufnr].omnifunc == "" then -- <C-x><C-o> completes from the server (0.8+ sets it itself)
    vim.bo[bufnr].omnifunc = "v:lua.vim.lsp.omnifunc"
  end
  return id
end

--- The dcml clients attached to a buffer.
function M.clients(bufnr)
  bufnr = (bufnr == nil or bufnr == 0) and vim.api.nvim_get_current_buf() or bufnr
  local attached
  if vim.lsp.get_clients then -- 0.10 and later
    attached = vim.lsp.get_clients({ bufnr = bufnr })
  else
    attached = vim.lsp.buf_get_clients(bufnr)
  end
  local found = {}
  for _, client in pairs(attached) do
    if client.name == M.config.name then
      table.insert(found, client)
    end
  end
  return found
end

local function language_of(name, target)
  local ext = (name or ""):match("%.(%w+)$")
  local by_ext = { java = "java", py = "python", c = target == "cpp" and "cpp" or "c", h = target == "cpp" and "cpp" or "c" }
  by_ext.hpp, by_ext.cpp, by_ext.cc, by_ext.hh = "cpp", "cpp", "cpp", "cpp"
  return by_ext[ext or ""] or ({ python = "python" })[target] or target
end

--- Opens the answer of `dcml.preview` ({target, files = {path = text}}) in scratch buffers.
function M.show_preview(result, target)
  local files = type(result) == "table" and result.files or result
  if type(files) == "string" then
    files = { [""] = files }
  end
  if type(files) ~= "table" or vim.tbl_isempty(files) then
    notify("the server generated no code", vim.log.levels.WARN)
    return
  end
  local names = vim.tbl_keys(files)
  table.sort(names)
  for _, name in ipairs(names) do
    vim.cmd("vnew")
    local buf = vim.api.nvim_get_current_buf()
    vim.api.nvim_buf_set_lines(buf, 0, -1, false, vim.split(files[name], "\n", { plain = true }))
    vim.bo[buf].buftype = "nofile"
    vim.bo[buf].bufhidden = "wipe"
    vim.bo[buf].swapfile = false
    pcall(vim.api.nvim_buf_set_name, buf, "dcml-preview://" .. (name ~= "" and name or target))
    vim.bo[buf].filetype = language_of(name, target)
    vim.bo[buf].modified = false
  end
end

local function report_written(result)
  local files = type(result) == "table" and (result.files or result.paths or result) or {}
  if vim.tbl_isempty(files) then
    notify("nothing was written")
  else
    notify(("wrote %d file%s: %s"):format(#files, #files == 1 and "" or "s", table.concat(files, ", ")))
  end
end

--- Runs the server's `dcml.generate` or `dcml.preview` for a buffer (`args`: {uri?, target, model?, outputDir?}).
function M.execute(command, args, bufnr)
  bufnr = (bufnr == nil or bufnr == 0) and vim.api.nvim_get_current_buf() or bufnr
  if #M.clients(bufnr) == 0 then
    notify("the language server is not attached to this buffer", vim.log.levels.ERROR)
    return
  end
  args = vim.tbl_extend("keep", args or {}, { uri = vim.uri_from_bufnr(bufnr) })
  local function run(target)
    args.target = target
    local params = { command = command, arguments = { args } }
    vim.lsp.buf_request(bufnr, "workspace/executeCommand", params, function(err, result)
      if err then
        report_error(err, command)
      elseif command == "dcml.preview" then
        M.show_preview(result, target)
      else
        report_written(result)
      end
    end)
  end
  if args.target and args.target ~= "" then
    run(args.target)
  else
    local targets = M.config.settings.dcml and M.config.settings.dcml.targets or TARGETS
    vim.ui.select(targets, { prompt = "DCML target" }, function(choice)
      if choice then
        run(choice)
      end
    end)
  end
end

-- The motion commands (the server's contract: dcml/motion_contract.py, docs/commands.md): ids and titles.
M.MOTION = { ["dcml.simulate"] = "Simulate", ["dcml.plan"] = "Plan", ["dcml.track"] = "Track", ["dcml.analyze"] = "Analyze" }
-- The table a command's scenario needs (the server's lens for it carries the first such scenario).
local NEEDS_SCENARIO = { ["dcml.plan"] = "[plan]", ["dcml.track"] = "[track]" }

--- Whether a URI or path names a plot the motion commands wrote (shown by `show_result`, not by showDocument).
function M.is_motion_plot(uri)
  return type(uri) == "string"
    and (uri:match("%.simulation%.svg$") or uri:match("%.plan%.svg$") or uri:match("%.track%.svg$")) ~= nil
end

--- The model under the cursor (the nearest `BEGIN Name` above `line`, 1-based), else the buffer's only model;
--- and every model's name.
function M.model_at(bufnr, line)
  local names, here = {}, nil
  for i, text in ipairs(vim.api.nvim_buf_get_lines(bufnr, 0, -1, false)) do
    local name = text:match("^%s*BEGIN%s+([%a_][%w_]*)")
    if name then
      if not vim.tbl_contains(names, name) then
        table.insert(names, name)
      end
      if i <= line then
        here = name
      end
    end
  end
  return here or (#names == 1 and names[1] or nil), names
end

-- Says that the plot could not be opened, with its path (and why).
local function open_failed(path, why)
  notify(("could not open the plot %s (%s)"):format(path, why), vim.log.levels.WARN)
end

-- Watches a viewer started by vim.ui.open (a vim.SystemObj, 0.10+): an exit status other than 0 is reported.
local function watch_viewer(process, program, path)
  local timer = uv.new_timer()
  local waited = 0
  timer:start(100, 100, vim.schedule_wrap(function()
    waited = waited + 100
    if timer:is_closing() then
      return
    end
    if not process:is_closing() then
      if waited >= 30000 then -- still running: a viewer that stays open
        timer:close()
      end
      return
    end
    timer:close()
    local done = process:wait() -- it has ended: at once
    if done and done.code ~= 0 then
      open_failed(path, ("%s exited with status %d"):format(program, done.code))
    end
  end))
end

--- Opens an image: `config.open_image(path)` when set (false: never), else vim.ui.open (0.10+), else xdg-open or
--- open. Returns whether something was started; a viewer that cannot be found or fails says so, with the path.
function M.open_image(path)
  local opener = M.config.open_image
  if opener == false then
    return false
  elseif type(opener) == "function" then
    return opener(path) ~= false
  elseif vim.ui.open then
    local ok, process, err = pcall(vim.ui.open, path)
    if not ok or not process then
      local why = tostring((ok and err) or (not ok and process) or "no viewer")
      open_failed(path, (why:gsub("^vim%.ui%.open: ", "")))
      return false
    end
    if type(process) == "table" and process.is_closing then
      watch_viewer(process, "the viewer", path)
    end
    return true
  end
  for _, program in ipairs({ "xdg-open", "open" }) do
    if vim.fn.executable(program) == 1 then
      local job = vim.fn.jobstart({ program, path }, {
        detach = true,
        on_exit = function(_, code)
          if code ~= 0 then
            open_failed(path, ("%s exited with status %d"):format(program, code))
          end
        end,
      })
      if job > 0 then
        return true
      end
      open_failed(path, program .. " could not be started")
      return false
    end
  end
  open_failed(path, "no viewer found: xdg-open or open")
  return false
end

local function result_buffer(name)
  for _, b in ipairs(vim.api.nvim_list_bufs()) do
    if vim.api.nvim_buf_get_name(b) == name then
      return b
    end
  end
  local buf = vim.api.nvim_create_buf(false, true)
  vim.api.nvim_buf_set_name(buf, name)
  vim.bo[buf].buftype = "nofile"
  vim.bo[buf].bufhidden = "hide"
  vim.bo[buf].swapfile = false
  return buf
end

--- Shows a motion command's answer ({command, model, summary, files, cancelled, ...}) in the scratch buffer
--- `dcml-result://<command>` (reused by the next run, shown in a split if it is not on screen), then opens the plot.
function M.show_result(result)
  if type(result) ~= "table" or type(result.summary) ~= "string" then
    notify("the server answered without a summary", vim.log.levels.WARN)
    return nil
  end
  local lines = {}
  if result.cancelled then
    table.insert(lines, "(stopped early: the best result so far)")
  end
  vim.list_extend(lines, vim.split(result.summary, "\n", { plain = true }))
  local roles = vim.tbl_keys(result.files or {})
  table.sort(roles)
  if #roles > 0 then
    table.insert(lines, "")
    table.insert(lines, "written:")
    for _, role in ipairs(roles) do
      table.insert(lines, ("  %s: %s"):format(role, result.files[role]))
    end
  end
  local buf = result_buffer("dcml-result://" .. tostring(result.command))
  vim.bo[buf].modifiable = true
  vim.api.nvim_buf_set_lines(buf, 0, -1, false, lines)
  vim.bo[buf].modifiable = false
  vim.bo[buf].modified = false
  if vim.fn.bufwinnr(buf) == -1 then
    vim.cmd("botright split")
    vim.api.nvim_win_set_buf(0, buf)
    vim.cmd("wincmd p")
  end
  local plot = result.files and result.files.plot
  -- (a viewer that is missing or fails is reported by open_image itself, with the path)
  if plot and not M.open_image(plot) and M.config.open_image ~= nil then
    notify("the plot is " .. plot)
  end
  return buf
end

-- The motion requests under way, by "client id:request id": { client, id, command, title, cancelling }.
M.running = {}

-- client.request (0.7–0.10) or client:request (0.11 and later, where the first form is deprecated).
local colon_methods = vim.fn.has("nvim-0.11") == 1

local function client_request(client, method, params, handler, bufnr)
  if colon_methods then
    return client:request(method, params, handler, bufnr)
  end
  return client.request(method, params, handler, bufnr)
end

local function client_cancel(client, id)
  if colon_methods then
    return client:cancel_request(id)
  end
  return client.cancel_request(id)
end

local function client_stopped(client)
  if colon_methods then
    return client:is_stopped()
  end
  return client.is_stopped()
end

--- Cancels the running motion commands (`$/cancelRequest`): a plan stops and answers with its best path so far, the
--- others end. A second :DcmlCancel stops waiting for a plan that has not answered. Returns how many were cancelled.
function M.cancel()
  local count = 0
  for key, run in pairs(M.running) do
    count = count + 1
    if client_stopped(run.client) then
      M.running[key] = nil
      notify(("%s: the language server has stopped"):format(run.title))
    elseif run.cancelling then
      M.running[key] = nil
      notify(("stopped waiting for %s"):format(run.title))
    else
      run.cancelling = true
      client_cancel(run.client, run.id)
      if run.command == "dcml.plan" then
        notify(("stopping %s: the best path so far follows"):format(run.title))
      else -- RequestCancelled is the client's own business: no answer comes to the handler
        M.running[key] = nil
        notify(("%s cancelled"):format(run.title))
      end
    end
  end
  if count == 0 then
    notify("no simulation, plan or analysis is running")
  end
  return count
end

--- Runs `dcml.simulate`, `dcml.plan`, `dcml.track` or `dcml.analyze` ({model?, scenario?, at?}) for a buffer: the model under the
--- cursor unless given (asked for when the buffer has several), the scenario the server's lens offers unless given.
function M.motion(command, opts, bufnr)
  bufnr = (bufnr == nil or bufnr == 0) and vim.api.nvim_get_current_buf() or bufnr
  if #M.clients(bufnr) == 0 then
    notify("the language server is not attached to this buffer", vim.log.levels.ERROR)
    return
  end
  opts = vim.deepcopy(opts or {})
  local args = { uri = opts.uri or vim.uri_from_bufnr(bufnr), model = opts.model, scenario = opts.scenario, at = opts.at }
  local function run()
    local client = M.clients(bufnr)[1]
    if not client then
      notify("the language server is not attached to this buffer", vim.log.levels.ERROR)
      return
    end
    local params = { command = command, arguments = { args } }
    local title = ("%s %s"):format(M.MOTION[command], args.model)
    local key
    local ok, request_id = client_request(client, "workspace/executeCommand", params, function(err, result)
      M.running[key] = nil
      if err then
        report_error(err, title)
      else
        M.show_result(result)
      end
    end, bufnr)
    if not ok or not request_id then
      notify(("%s: the language server is not running (:DcmlRestart)"):format(title), vim.log.levels.ERROR)
      return
    end
    key = ("%d:%d"):format(client.id, request_id)
    M.running[key] = { client = client, id = request_id, command = command, title = title }
    notify(("%s… (:DcmlCancel stops it)"):format(title))
  end
  local function with_scenario()
    if args.scenario or not NEEDS_SCENARIO[command] then
      return run()
    end
    local params = { textDocument = { uri = args.uri } }
    vim.lsp.buf_request(bufnr, "textDocument/codeLens", params, function(_, lenses)
      for _, lens in ipairs(lenses or {}) do
        local given = lens.command and lens.command.arguments and lens.command.arguments[1]
        if lens.command and lens.command.command == command and given and given.model == args.model then
          args.scenario = given.scenario
        end
      end
      if not args.scenario then
        notify(("no scenario with a %s table names %s: :Dcml%s path/to/scenario.toml"):format(
          NEEDS_SCENARIO[command], args.model, M.MOTION[command]), vim.log.levels.ERROR)
        return
      end
      run()
    end)
  end
  if args.model then
    return with_scenario()
  end
  local here, names = M.model_at(bufnr, vim.api.nvim_win_get_cursor(0)[1])
  if here then
    args.model = here
    return with_scenario()
  elseif #names == 0 then
    notify("this buffer has no model (BEGIN Name … END;)", vim.log.levels.ERROR)
    return
  end
  vim.ui.select(names, { prompt = M.MOTION[command] .. " which model?" }, function(choice)
    if choice then
      args.model = choice
      with_scenario()
    end
  end)
end

--- `:DcmlAnalyze theta=0.5 x=1` → { theta = 0.5, x = 1 } (nil without words; an error for a word that is not one).
function M.parse_point(text)
  local point, any = {}, false
  for word in (text or ""):gmatch("%S+") do
    local name, value = word:match("^([%a_][%w_]*)=(.+)$")
    local number = value and tonumber(value)
    if not number then
      error(("`%s` is not NAME=NUMBER, e.g. theta=0.5"):format(word), 0)
    end
    point[name], any = number, true
  end
  return any and point or nil
end

--- Runs the server's code lens of `dcml.generate` or `dcml.preview` (`args`: {uri, target, model, targets?}) and
--- shows its answer. The one "Generate…" lens lists the offered targets in `targets`: the user picks one of them
--- (vim.ui.select), the lens's own `target` being only the first.
function M.run_lens(name, args, bufnr)
  args = vim.deepcopy(type(args) == "table" and args or {})
  local targets = args.targets
  args.targets = nil -- not one of the command's arguments
  if type(targets) ~= "table" or #targets < 2 then
    return M.execute(name, args, bufnr)
  end
  local verb = name == "dcml.preview" and "Show the code" or "Generate code"
  vim.ui.select(targets, { prompt = verb .. " for which target?" }, function(choice)
    if choice then
      args.target = choice
      M.execute(name, args, bufnr)
    end
  end)
end

-- The server's code lenses run `dcml.generate` and `dcml.preview`: show their answers.
local function lens_command(name)
  return function(command, ctx)
    M.run_lens(name, command.arguments and command.arguments[1], ctx and ctx.bufnr)
  end
end

local function complete_targets()
  return TARGETS
end

--- Configures the plugin and starts the server for every `dcml` buffer, now and later.
function M.setup(opts)
  M.config = vim.tbl_deep_extend("force", vim.deepcopy(M.defaults), opts or {})
  if opts and opts.cmd then -- a list is replaced, not merged
    M.config.cmd = opts.cmd
  end
  warned_missing = false
  if vim.filetype and vim.filetype.add then
    vim.filetype.add({ extension = { dcml = "dcml" } })
  end
  vim.lsp.commands["dcml.generate"] = lens_command("dcml.generate")
  vim.lsp.commands["dcml.preview"] = lens_command("dcml.preview")
  for command in pairs(M.MOTION) do
    vim.lsp.commands[command] = function(lens, ctx)
      M.motion(command, lens.arguments and lens.arguments[1] or {}, ctx and ctx.bufnr)
    end
  end

  local group = vim.api.nvim_create_augroup("dcml_lsp", { clear = true })
  vim.api.nvim_create_autocmd("FileType", {
    group = group,
    pattern = M.config.filetypes,
    callback = function(event)
      M.start(event.buf)
    end,
  })
  local command_opts = { nargs = "?", complete = complete_targets }
  vim.api.nvim_create_user_command("DcmlGenerate", function(event)
    M.execute("dcml.generate", { target = event.args ~= "" and event.args or nil })
  end, vim.tbl_extend("force", command_opts, { desc = "DCML: generate code for a target (java, python, c, cpp, casadi)" }))
  vim.api.nvim_create_user_command("DcmlPreview", function(event)
    M.execute("dcml.preview", { target = event.args ~= "" and event.args or nil })
  end, vim.tbl_extend("force", command_opts, { desc = "DCML: show the generated code" }))
  local function scenario_arg(event)
    return event.args ~= "" and vim.fn.fnamemodify(event.args, ":p") or nil
  end
  vim.api.nvim_create_user_command("DcmlSimulate", function(event)
    M.motion("dcml.simulate", { scenario = scenario_arg(event) })
  end, { nargs = "?", complete = "file", desc = "DCML: simulate the model under the cursor [with this scenario]" })
  vim.api.nvim_create_user_command("DcmlPlan", function(event)
    M.motion("dcml.plan", { scenario = scenario_arg(event) })
  end, { nargs = "?", complete = "file", desc = "DCML: plan a path for the model under the cursor [scenario]" })
  vim.api.nvim_create_user_command("DcmlTrack", function(event)
    M.motion("dcml.track", { scenario = scenario_arg(event) })
  end, { nargs = "?", complete = "file", desc = "DCML: track the plan or schedule with an LQR [scenario]" })
  vim.api.nvim_create_user_command("DcmlAnalyze", function(event)
    local ok, point = pcall(M.parse_point, event.args)
    if not ok then
      notify(point, vim.log.levels.ERROR)
      return
    end
    M.motion("dcml.analyze", { at = point })
  end, { nargs = "*", desc = "DCML: analyse the model under the cursor [linearized at NAME=VALUE…]" })
  vim.api.nvim_create_user_command("DcmlCancel", function()
    M.cancel()
  end, { desc = "DCML: stop the running simulation, plan, track or analysis (a plan keeps its best path)" })
  vim.api.nvim_create_user_command("DcmlRestart", function()
    for _, client in ipairs(M.clients(0)) do
      vim.lsp.stop_client(client.id)
    end
    clients_by_root = {}
    vim.defer_fn(function()
      for _, buf in ipairs(vim.api.nvim_list_bufs()) do
        if vim.api.nvim_buf_is_loaded(buf) and vim.tbl_contains(M.config.filetypes, vim.bo[buf].filetype) then
          M.start(buf)
        end
      end
    end, 500)
  end, { desc = "DCML: restart the language server" })

  -- Buffers that already have the filetype (setup() called late, e.g. by a lazy plugin manager).
  for _, buf in ipairs(vim.api.nvim_list_bufs()) do
    if vim.api.nvim_buf_is_loaded(buf) and vim.tbl_contains(M.config.filetypes, vim.bo[buf].filetype) then
      M.start(buf)
    end
  end
  return M
end

return M
