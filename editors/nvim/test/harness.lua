-- What every headless test script shares: its spec (DCML_TEST_SPEC, JSON), the report it writes as JSON to
-- spec.out (tests/test_editors_nvim.py asserts on it), how it ends, and waiting for a result buffer.
-- Each script loads it with dofile(); `default_timeout` is the script's own wait when the spec gives none.
return function(default_timeout)
  local harness = {}
  harness.spec = vim.json.decode(vim.env.DCML_TEST_SPEC)
  harness.timeout = harness.spec.timeout_ms or default_timeout
  local v = vim.version()
  harness.report = { nvim = tostring(v.major) .. "." .. v.minor .. "." .. v.patch }

  -- Writes the report (with the messages seen) and quits: 0 on success, else that exit status.
  function harness.finish(code)
    harness.report.messages = vim.fn.execute("messages")
    vim.fn.writefile({ vim.json.encode(harness.report) }, harness.spec.out)
    vim.cmd((code == 0 and "qall!" or "cquit! " .. code))
  end

  -- The text of the buffer named `name` once it has any (nil when it never comes within the timeout).
  function harness.result_text(name)
    local text
    vim.wait(harness.timeout, function()
      for _, b in ipairs(vim.api.nvim_list_bufs()) do
        if vim.api.nvim_buf_get_name(b) == name then
          text = table.concat(vim.api.nvim_buf_get_lines(b, 0, -1, false), "\n")
          return text ~= ""
        end
      end
      return false
    end, 50)
    return text
  end

  return harness
end
